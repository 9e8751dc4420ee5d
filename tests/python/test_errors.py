# SPDX-License-Identifier: MIT
"""Wrong shapes, dtypes and values raise ipend.InvalidArgument (a ValueError) naming the
argument; nothing broadcasts; no call crashes."""

import os

import numpy as np
import pytest

import ipend
from conftest import MODELS


@pytest.fixture(scope="module")
def model():
    return ipend.Model.from_file(os.path.join(MODELS, "double.json"))


def test_invalid_argument_is_a_value_error():
    assert issubclass(ipend.InvalidArgument, ValueError)
    assert issubclass(ipend.SimulationError, RuntimeError)


def test_accepted_inputs_give_the_same_result(model):
    """float64 arrays are read in place; lists, integers and float32 are converted exactly;
    a non-contiguous view is copied."""
    q = np.array([0.0, 1.0, -2.0])
    v = np.zeros(3)
    ref = model.forward_dynamics(q, v, 1.0)
    assert np.array_equal(model.forward_dynamics([0, 1, -2], [0, 0, 0], 1), ref)
    assert np.array_equal(model.forward_dynamics(q.astype(np.float32), v.astype(np.int32), np.float64(1)), ref)
    wide = np.zeros((3, 2))
    wide[:, 0] = q
    assert np.array_equal(model.forward_dynamics(wide[:, 0], v, 1.0), ref)
    assert ref.dtype == np.float64 and ref.shape == (3,)
    out = model.forward_dynamics(q, v, 1.0)
    out[0] = 99.0  # a new array every call: the cached workspace is not exposed
    assert np.array_equal(model.forward_dynamics(q, v, 1.0), ref)


@pytest.mark.parametrize("bad, message", [
    (np.zeros(2), r"^q: expected shape \(3,\), got \(2,\)$"),
    (np.zeros((1, 3)), r"^q: expected shape \(3,\), got \(1, 3\)$"),
    (np.zeros(()), r"^q: expected shape \(3,\), got \(\)$"),
    (np.zeros(3, dtype=complex), r"^q: expected real numbers \(float64\), got dtype complex128$"),
    (np.zeros(3, dtype=bool), r"^q: expected real numbers \(float64\), got dtype bool$"),
    (np.array(["a", "b", "c"]), r"^q: expected real numbers \(float64\), got dtype <U1$"),
    (np.array([None, None, None]), r"^q: expected real numbers \(float64\), got dtype object$"),
    (np.zeros(3, dtype=np.longdouble), r"^q: expected float64, got dtype float128"),
    ("abc", r"^q: expected real numbers"),
    (None, r"^q: expected real numbers \(float64\), got dtype object$"),
    (np.array([0.0, np.nan, 0.0]), r"^q\[1\]: must be finite, got nan$"),
])
def test_bad_q(model, bad, message):
    with pytest.raises(ipend.InvalidArgument, match=message):
        model.forward_dynamics(bad, np.zeros(3), 0.0)


def test_every_argument_is_named(model):
    z3, z6 = np.zeros(3), np.zeros(6)
    cases = [
        (lambda: model.forward_dynamics(z3, np.zeros(4), 0.0), r"^v: expected shape \(3,\)"),
        (lambda: model.forward_dynamics(z3, z3, "1"), r"^u: expected a real number, got str$"),
        (lambda: model.forward_dynamics(z3, z3, True), r"^u: expected a real number, got bool$"),
        (lambda: model.forward_dynamics(z3, z3, np.zeros(1)), r"^u: expected a real number"),
        (lambda: model.forward_dynamics(z3, z3, float("inf")), r"^u: must be finite, got inf$"),
        (lambda: model.inverse_dynamics(z3, z3, np.zeros(2)), r"^qdd: expected shape \(3,\)"),
        (lambda: model.mass_matrix(np.zeros(4)), r"^q: expected shape \(3,\)"),
        (lambda: model.step(z3, 0.0, 0.01), r"^z: expected shape \(6,\), got \(3,\)$"),
        (lambda: model.step(z6, 0.0, -0.01), r"^dt: must be > 0 and finite, got -0.01$"),
        (lambda: model.step(z6, 0.0, 0.01, method="rk5"), r"^method: unknown value 'rk5'"),
        (lambda: model.forward_dynamics_batch(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros(5)),
         r"^u: expected shape \(4,\), got \(5,\)$"),
        (lambda: model.forward_dynamics_batch(np.zeros((4, 3)), np.zeros((3, 3)), np.zeros(4)),
         r"^v: expected shape \(4, 3\), got \(3, 3\)$"),
        (lambda: model.forward_dynamics_batch(np.zeros(3), np.zeros(3), np.zeros(1)),
         r"^q: expected shape \(B, 3\), got \(3,\)$"),
        (lambda: model.forward_dynamics_batch(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2), threads=-1),
         r"^threads: must be an integer >= 0 \(0: every core\), got -1$"),
        (lambda: model.step_batch(np.zeros((2, 5)), np.zeros(2), 0.01), r"^z: expected shape \(B, 6\)"),
        (lambda: model.linearize(np.zeros(2)), r"^q: expected shape \(3,\)"),
        (lambda: model.equilibrium("sideways"), r"^equilibrium: unknown equilibrium 'sideways'"),
        (lambda: ipend.lqr(np.eye(2), np.ones((3, 1)), np.eye(2), np.eye(1)), r"^B: expected 2 rows, got 3x1$"),
        (lambda: ipend.lqr(np.eye(2), np.ones(2), np.eye(2), np.eye(1)), r"^B: expected a 2-D array, got shape \(2,\)$"),
        (lambda: ipend.Model.from_dict({"cart": {"mass": 1}, "links": [{"mass": -0.2, "length": 1}]}),
         r"^links\[0\]\.mass: must be > 0, got -0.2$"),
        (lambda: ipend.Model.from_dict({"cart": {"mass": 1}, "links": [{"mass": float("nan"), "length": 1}]}),
         r"^model: every number must be finite"),
        (lambda: ipend.Model.from_dict([1, 2]), r"^model: expected a dict, got list$"),
        (lambda: ipend.Model.from_file("/nonexistent.json"),
         r"^/nonexistent.json: cannot open: No such file or directory$"),
    ]
    for call, message in cases:
        with pytest.raises(ipend.InvalidArgument, match=message):
            call()


def test_batch_errors_name_the_row(model):
    Q = np.zeros((100, 3))
    Q[37, 2] = np.inf
    Q[80, 1] = np.nan
    for threads in (1, 2):
        with pytest.raises(ipend.InvalidArgument, match=r"^row 37: q\[2\]: must be finite, got inf$"):
            model.forward_dynamics_batch(Q, np.zeros((100, 3)), np.zeros(100), threads=threads)
        Z = np.zeros((100, 6))
        Z[37, 4] = np.nan
        with pytest.raises(ipend.InvalidArgument, match=r"^row 37: z\[4\]: must be finite, got nan$"):
            model.step_batch(Z, np.zeros(100), 0.01, threads=threads)
