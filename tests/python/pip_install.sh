#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `pip install --no-build-isolation .` into a temporary venv that sees Debian's numpy and
# setuptools (PEP 668 forbids installing into the system Python), then imports the installed
# package outside the source tree and runs a forward-dynamics call, loads a shipped model file
# (ipend.models) and runs a CartPoleV1 episode.
# Not part of tests/run.sh: it compiles the extension a second time (314 s on the loaded 2-core VM).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
python="${PYTHON:-/usr/bin/python3}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$python" -m venv --system-site-packages "$work/venv"
# A copy of the tracked sources: pip's in-tree build writes build/ and *.egg-info next to setup.py.
mkdir -p "$work/src" && (cd "$root" && git ls-files -z | xargs -0 tar cf - | tar xf - -C "$work/src")
"$work/venv/bin/pip" install --no-build-isolation --no-index "$work/src"
cd "$work"
"$work/venv/bin/python" - "$root/examples/models/double.json" <<'PY'
import sys
import numpy as np
import ipend
from ipend import envs
assert ipend.__file__.startswith(sys.prefix), ipend.__file__   # the installed copy
m = ipend.Model.from_file(sys.argv[1])
qdd = m.forward_dynamics(np.array([0.0, 0.1, -0.05]), np.zeros(3), 1.0)
M = m.mass_matrix(np.array([0.0, 0.1, -0.05]))
assert np.allclose(M @ qdd + m.bias_forces(np.array([0.0, 0.1, -0.05]), np.zeros(3)), [1, 0, 0])
# The example model files ship as package data: the installed copy reads its own.
assert "double" in ipend.models.names(), ipend.models.names()
assert ipend.models.path("double").startswith(sys.prefix), ipend.models.path("double")
assert np.array_equal(ipend.models.load("double").mass_matrix(np.array([0.0, 0.1, -0.05])), M)
env = envs.CartPoleV1()
env.reset(seed=0)
steps = 0
while not any(env.step(steps % 2)[2:4]):
    steps += 1
print(f"pip install: ok ({ipend.__file__}, CartPoleV1 episode of {steps + 1} steps)")
PY
echo "pip_install.sh: ${SECONDS} s"
