# SPDX-License-Identifier: MIT
"""Fixtures of the Python tests: the package from <build>/python (PYTHONPATH, set by CTest),
the C++ reference program (IPEND_PY_REFERENCE) and the repository (IPEND_SOURCE_DIR)."""

import json
import os
import subprocess

import numpy as np
import pytest

SOURCE_DIR = os.environ.get("IPEND_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
MODELS = os.path.join(SOURCE_DIR, "examples", "models")

# Model variants the bindings are checked on: the example files (one, two with and without a
# weight, three and ten links) and two written here (relative angles, absolute friction, a
# bottom/ccw frame, acceleration input, the simplified model).
VARIANTS = {
    "bottom_ccw_relative": {
        "gravity": 9.81, "frame": {"reference": "bottom", "direction": "ccw"}, "angles": "relative",
        "friction": "absolute", "cart": {"mass": 1.2, "damping": 0.3},
        "links": [{"mass": 0.4, "length": 0.6, "damping": 0.02, "com": 0.25, "inertia": 0.01},
                  {"mass": 0.3, "length": 0.5, "damping": 0.01,
                   "weight": {"shape": "ring", "mass": 0.1, "inner_radius": 0.02, "outer_radius": 0.04}},
                  {"mass": 0.2, "length": 0.4}],
    },
    "acceleration_simplified": {
        "frame": {"reference": "left", "direction": "cw"}, "input": "acceleration", "simplified": True,
        "cart": {"mass": 2.0}, "links": [{"mass": 0.3, "length": 0.7}, {"mass": 0.2, "length": 0.5}],
    },
    "coulomb_double": {
        "coulomb_velocity": 0.2, "cart": {"mass": 1.1, "damping": 0.2, "coulomb": 0.9},
        "links": [{"mass": 0.4, "length": 0.5, "damping": 0.01, "coulomb": 0.05},
                  {"mass": 0.3, "length": 0.4, "coulomb": 0.02}],
    },
}
FILES = ["single.json", "double.json", "double_sphere.json", "triple_ilmenau.json", "chain10.json",
         "cartpole_gymnasium.json"]


def model_paths(tmp_dir):
    paths = {f: os.path.join(MODELS, f) for f in FILES}
    for name, d in VARIANTS.items():
        p = os.path.join(tmp_dir, name + ".json")
        with open(p, "w") as f:
            json.dump(d, f)
        paths[name] = p
    return paths


@pytest.fixture(scope="session")
def models(tmp_path_factory):
    return model_paths(str(tmp_path_factory.mktemp("models")))


def random_cases(nv, count, seed):
    rng = np.random.default_rng(seed)
    return [{"q": rng.uniform(-2, 2, nv), "v": rng.uniform(-3, 3, nv), "u": float(rng.uniform(-5, 5)),
             "qdd": rng.uniform(-4, 4, nv), "dt": float(rng.choice([0.01, 0.02, 1e-3]))}
            for _ in range(count)]


def reference(path, cases):
    """The C++ results (tests/python/reference.cpp) for the cases, parsed exactly (17 digits)."""
    exe = os.environ.get("IPEND_PY_REFERENCE")
    assert exe and os.path.exists(exe), "IPEND_PY_REFERENCE must name the built ipend_py_reference"
    text = json.dumps([{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in c.items()} for c in cases])
    out = subprocess.run([exe, path], input=text, capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def as_array(x):
    """A reference value as a float64 array (JSON null, a NaN, back to NaN)."""
    return np.array(x, dtype=np.float64) if not isinstance(x, list) else np.array(
        [[np.nan if e is None else e for e in row] if isinstance(row, list) else (np.nan if row is None else row)
         for row in x], dtype=np.float64)


def assert_bits(actual, expected, what=""):
    """Bit-equal: the same float64 values (NaN where the reference has NaN)."""
    a = np.asarray(actual, dtype=np.float64)
    e = as_array(expected)
    assert a.shape == e.shape, f"{what}: shape {a.shape} != {e.shape}"
    same = (a == e) | (np.isnan(a) & np.isnan(e))
    assert same.all(), f"{what}: differs at {np.argwhere(~same)[:3].tolist()}: {a[~same][:3]} vs {e[~same][:3]}"
