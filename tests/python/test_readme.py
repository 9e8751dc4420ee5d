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


def test_every_example_model_is_described():
    """examples/models/README.md has a row for every model file, and the README's list of the
    example models names each one's kind (triple_ilmenau.json was missing from both)."""
    folder = os.path.join(SOURCE_DIR, "examples", "models")
    files = sorted(f for f in os.listdir(folder) if f.endswith(".json"))
    table = open(os.path.join(folder, "README.md"), encoding="utf-8").read()
    rows = re.findall(r"^\| `([^`]+\.json)` \|", table, re.M)
    assert sorted(rows) == files
    readme = " ".join(open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8").read().split())
    listed = readme[readme.index("the example models ("):]
    listed = listed[: listed.index(")")]
    for kind in ("stand-in", "Bogdanov", "CartPole", "Quanser", "triple", "10-link"):
        assert kind in listed, (kind, listed)


def test_readme_gives_the_durations_of_the_two_commands():
    """Each of the two commands says how long it takes (measured), before its code block."""
    text = open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8").read()
    section = text[text.index("## The two commands"):text.index("## Using the library")]
    before_main = section[: section.index("bash examples/run.sh")]
    before_tests = section[section.index("bash examples/run.sh"): section.index("bash tests/run.sh")]
    assert re.search(r"about \d+ min", before_main), before_main
    assert re.search(r"about \d+ min", before_tests), before_tests
