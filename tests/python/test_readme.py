# SPDX-License-Identifier: MIT
"""The README's Python example runs as it is, from the repository's top folder."""

import os
import re

import numpy as np

from conftest import SOURCE_DIR


def test_readme_python_example(monkeypatch):
    text = open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8").read()
    section = text[text.index("## Python"):]
    blocks = re.findall(r"```python\n(.*?)```", section[: section.index("\n## ", 3)], re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(SOURCE_DIR)
    scope = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)
    assert scope["obs"].shape == (4096, 6) and scope["K"].shape == (1, 6)
    M = scope["model"].mass_matrix(np.array([0.0, 0.1, -0.05]))
    h = scope["model"].bias_forces(np.array([0.0, 0.1, -0.05]), np.zeros(3))
    assert np.allclose(M @ scope["qdd"] + h, [1.0, 0.0, 0.0], atol=1e-12)
