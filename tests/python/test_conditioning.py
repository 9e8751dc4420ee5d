# SPDX-License-Identifier: MIT
"""Ill-conditioned models (docs/MODEL_FILES.md, "Ill-conditioned models"): the one-state calls
that solve with M(q) warn with a RuntimeWarning and still return their result; well-conditioned
models (every example, and a 1e12 kg cart under light links, whose cond2(M) is 1e24) never warn."""

import glob
import os
import warnings

import numpy as np
import pytest

import ipend
from conftest import MODELS

# The heavy-tip model: a cart and two links of 1e-12 kg under a 1e12 kg tip.
HEAVY_TIP = {"cart": {"mass": 1e-12},
             "links": [{"mass": 1e-12, "length": 1.0},
                       {"mass": 1e-12, "length": 1.0, "weight": {"shape": "point", "mass": 1e12}}]}
HEAVY_CART = {"cart": {"mass": 1e12}, "links": [{"mass": 1e-12, "length": 1.0}, {"mass": 1e-12, "length": 1.0}]}
Q = np.array([0.0, 0.3, 0.5])


def calls(model, q):
    """Each one-state call that solves with M(q), at q (at rest, u = 0)."""
    nv = model.nv
    v = np.zeros(nv)
    return {
        "forward_dynamics": lambda: model.forward_dynamics(q, v, 0.0),
        "forward_dynamics_derivatives": lambda: model.forward_dynamics_derivatives(q, v, 0.0),
        "step": lambda: model.step(np.concatenate([q, v]), 0.0, 1e-9),
        "linearize": lambda: model.linearize(q),
        "simulate": lambda: ipend.simulate(model, 1e-9, q0=q, dt=1e-9, stepper="rk4", step_size=1e-10),
    }


@pytest.mark.parametrize("name", ["forward_dynamics", "forward_dynamics_derivatives", "step",
                                  "linearize", "simulate"])
def test_the_heavy_tip_model_warns(name):
    model = ipend.Model.from_dict(HEAVY_TIP)
    with pytest.warns(RuntimeWarning, match=r"M\(q\) is ill-conditioned \(.*condition estimate .* > 1e\+12\)"):
        calls(model, Q)[name]()


def test_the_warning_names_the_callers_line_and_the_result_is_returned():
    model = ipend.Model.from_dict(HEAVY_TIP)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        qdd = model.forward_dynamics(Q, np.zeros(3), 0.0)
        ipend.simulate(model, 1e-9, q0=Q, dt=1e-9, stepper="rk4", step_size=1e-10)
    assert [w.category for w in seen] == [RuntimeWarning, RuntimeWarning]
    assert all(w.filename == __file__ for w in seen)  # the user's line, not ipend's
    assert "docs/MODEL_FILES.md" in str(seen[0].message)
    assert qdd.shape == (3,) and np.all(np.isfinite(qdd))


def test_warnings_as_errors_raise():
    model = ipend.Model.from_dict(HEAVY_TIP)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RuntimeWarning):
            model.forward_dynamics(Q, np.zeros(3), 0.0)


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(MODELS, "*.json"))),
                         ids=os.path.basename)
def test_no_example_model_warns(path):
    model = ipend.Model.from_file(path)
    rng = np.random.default_rng(len(path))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for q in [np.zeros(model.nv)] + [rng.uniform(-3.2, 3.2, model.nv) for _ in range(5)]:
            for call in calls(model, q).values():
                call()


def test_a_heavy_cart_under_light_links_does_not_warn():
    """cond2(M) is 1e24 here, but nothing cancels: q̈ is exact (tests/test_conditioning.cpp)."""
    model = ipend.Model.from_dict(HEAVY_CART)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for call in calls(model, Q).values():
            call()
