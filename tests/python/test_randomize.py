# SPDX-License-Identifier: MIT
"""CartPendulumVector(randomize=...): each copy's model drawn at its resets from the env's seeded
generator, reported in info["parameters"], and stepped as that model's own Model.step would step
it (checked against models built here from the reported values, one Model.step at a time)."""

import copy
import json
import os

import numpy as np
import pytest

import ipend
from ipend import envs
from conftest import MODELS

DOUBLE = os.path.join(MODELS, "double.json")


def load(name):
    with open(os.path.join(MODELS, name)) as f:
        return json.load(f)


def model_with(base, values):
    """The model file `base` with each field path set to its value, built by hand."""
    d = copy.deepcopy(base)
    for path, value in values.items():
        parts = path.split(".")
        node = d
        if parts[0] == "links":
            node = d["links"][int(parts[1]) - 1]
            parts = parts[2:]
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = float(value)
    return ipend.Model.from_dict(d)


WIDE = {"cart.mass": (0.7, 1.3), "links.*.mass": (0.6, 1.4), "links.*.length": (0.8, 1.2),
        "links.*.com": (0.8, 1.1), "links.*.inertia": (0.5, 1.5), "links.*.damping": (0.5, 2.0),
        "cart.damping": (0.5, 2.0), "gravity": (0.9, 1.1)}


@pytest.mark.parametrize("name, randomize, extra", [
    ("double.json", WIDE, {}),
    ("cartpole_gymnasium.json", {"cart.mass": (0.5, 2.0), "links.*.length": (0.5, 1.5)}, {}),
    ("double_sphere.json", {"links.*.weight.mass": (0.5, 1.5), "links.*.weight.position": (0.6, 1.0),
                            "links.1.mass": (0.9, 1.1)}, {}),
    ("triple_ilmenau.json", {"links.*.mass": (0.8, 1.2), "cart.mass": (0.8, 1.2)}, {}),
    ("double.json", {"cart.coulomb": (0.5, 1.5), "coulomb_velocity": (0.5, 2.0)},
     {"cart": {"mass": 1.5, "damping": 0.5, "coulomb": 0.3}}),
])
def test_each_copy_is_its_own_model(name, randomize, extra):
    """Every copy's observations are the rollout of Model.step on a model built here from the
    copy's reported parameters, bit for bit, across autoresets (which draw a new model); 6 copies
    (a group of 4 lanes and a remainder), RK4, no limits, truncation every 7 steps."""
    base = dict(load(name), **extra)
    n = 6
    vec = envs.CartPendulumVector(n, model=base, dt=0.01, x_threshold=None, theta_threshold=None,
                                  max_episode_steps=7, randomize=randomize, threads=2)
    obs, info = vec.reset(seed=11)
    params = info["parameters"]
    assert sorted(params) == sorted(vec.randomized_fields)
    models = [model_with(base, {k: v[i] for k, v in params.items()}) for i in range(n)]
    z = obs.copy()
    rng = np.random.default_rng(3)
    redrawn = 0
    for step in range(16):
        actions = rng.integers(0, 2, n)
        obs, _, _, truncated, info = vec.step(actions)
        for i in range(n):
            if step in (7, 15):  # the step after truncation: copy i reset, with a new model
                new = {k: v[i] for k, v in info["parameters"].items()}
                redrawn += any(new[k] != params[k][i] for k in new)
                models[i] = model_with(base, new)
                z[i] = obs[i]
            else:
                z[i] = models[i].step(z[i], 10.0 if actions[i] else -10.0, 0.01)
                assert np.array_equal(obs[i], z[i]), f"copy {i}, step {step}"
        params = {k: v.copy() for k, v in info["parameters"].items()}
    assert redrawn == 2 * n, "every autoreset drew a new model"
    # The same copies on the base model drift apart: the test sees the randomized models.
    assert not np.array_equal(ipend.Model.from_dict(base).step(z[0], 10.0, 0.01), models[0].step(z[0], 10.0, 0.01))


def test_seeded_reproducibility_and_independent_draws():
    def run(seed):
        vec = envs.CartPendulumVector(5, model=DOUBLE, max_episode_steps=4, randomize=WIDE)
        out = [vec.reset(seed=seed)]
        for _ in range(9):
            out.append(vec.step(np.ones(5, dtype=int)))
        return out

    a, b, c = run(2), run(2), run(3)
    for x, y in zip(a, b):
        assert np.array_equal(x[0], y[0])
        for k in x[-1]["parameters"]:
            assert np.array_equal(x[-1]["parameters"][k], y[-1]["parameters"][k])
    assert not np.array_equal(a[0][1]["parameters"]["cart.mass"], c[0][1]["parameters"]["cart.mass"])
    p = a[0][1]["parameters"]
    # "*" expands into fields drawn independently, and copies draw independently.
    assert not np.array_equal(p["links.1.mass"] / 0.5, p["links.2.mass"] / 0.75)
    assert len(set(p["cart.mass"])) == 5


def test_parameters_within_bounds_and_defaults_scaled():
    vec = envs.CartPendulumVector(2000, model=DOUBLE, randomize={"links.*.com": (0.5, 0.9), "cart.mass": (1.0, 1.0)})
    _, info = vec.reset(seed=0)
    p = info["parameters"]
    assert sorted(p) == ["cart.mass", "links.1.com", "links.2.com"]
    # com is not in double.json: its default L/2 is what the factor multiplies.
    for path, half_length in (("links.1.com", 0.25), ("links.2.com", 0.375)):
        f = p[path] / half_length
        assert p[path].shape == (2000,) and f.min() >= 0.5 - 1e-15 and f.max() <= 0.9 + 1e-15
        assert f.min() < 0.52 and f.max() > 0.88, "the draws cover the range"
    assert np.all(p["cart.mass"] == 1.5), "a (1, 1) range keeps the field"


def test_reset_redraws_and_autoreset_redraws_only_the_reset_copies():
    free = dict(model=DOUBLE, x_threshold=None, theta_threshold=None, max_episode_steps=3)
    vec = envs.CartPendulumVector(8, randomize={"cart.mass": (0.5, 2.0)}, **free)
    ones = np.ones(8, dtype=int)
    _, info = vec.reset(seed=5)
    first = info["parameters"]["cart.mass"].copy()
    _, info = vec.reset()
    p0 = info["parameters"]["cart.mass"].copy()
    assert np.all(first != p0), "reset draws every copy's model again"
    # reset_mask: only copies 1 and 6 reset (a new model, their step count back to 0).
    vec.step(ones)
    mask = np.zeros(8, dtype=bool)
    mask[[1, 6]] = True
    _, info = vec.reset(options={"reset_mask": mask})
    p1 = info["parameters"]["cart.mass"].copy()
    assert np.all(p1[mask] != p0[mask]) and np.array_equal(p1[~mask], p0[~mask])
    tr = vec.step(ones)[3]
    tr = vec.step(ones)[3]
    assert np.array_equal(tr, ~mask), "the other copies truncate at their 3rd step"
    _, _, _, tr2, info = vec.step(ones)  # they reset now (a new model), 1 and 6 truncate
    p2 = info["parameters"]["cart.mass"].copy()
    assert np.array_equal(tr2, mask)
    assert np.all(p2[~mask] != p1[~mask]) and np.array_equal(p2[mask], p1[mask])
    p3 = vec.step(ones)[4]["parameters"]["cart.mass"]
    assert np.all(p3[mask] != p2[mask]) and np.array_equal(p3[~mask], p2[~mask])


@pytest.mark.parametrize("randomize, message", [
    ({"cart.masss": (0.9, 1.1)}, r"^randomize: 'cart.masss' is not a field that can be randomized \(randomizable: gravity"),
    ({"angles": (0.9, 1.1)}, r"^randomize: 'angles' chooses the model's structure"),
    ({"frame.reference": (1, 1)}, r"^randomize: 'frame.reference' chooses the model's structure"),
    ({"links.3.mass": (0.9, 1.1)}, r"^randomize: 'links.3.mass': no such link \(links count 1 ... 2, or \*\)"),
    ({"links.*.weight.mass": (0.9, 1.1)}, r"^randomize: 'links.\*.weight.mass': no link of this model has a weight"),
    ({"cart.mass": (1.2, 0.8)}, r"^randomize\['cart.mass'\]: need lo <= hi, got \(1.2, 0.8\)"),
    ({"cart.mass": (0, 1)}, r"^randomize\['cart.mass'\]: the factors must be > 0 and finite, got \(0, 1\)"),
    ({"cart.mass": (-1.0, 1)}, r"^randomize\['cart.mass'\]: the factors must be > 0 and finite"),
    ({"cart.mass": (1, float("inf"))}, r"^randomize\['cart.mass'\]: the factors must be > 0 and finite, got \(1, inf\)"),
    ({"cart.mass": (1, float("nan"))}, r"^randomize\['cart.mass'\]: the factors must be > 0 and finite"),
    ({"cart.mass": 1.1}, r"^randomize\['cart.mass'\]: expected a \(lo, hi\) pair of real factors, got 1.1"),
    ({"cart.mass": ("a", "b")}, r"^randomize\['cart.mass'\]: expected a \(lo, hi\) pair"),
    ({"links.*.mass": (1, 1), "links.2.mass": (1, 1)}, r"^randomize: 'links.2.mass' is named twice"),
    ({}, r"^randomize: expected a non-empty dict"),
    ([("cart.mass", (1, 1))], r"^randomize: expected a non-empty dict"),
])
def test_bad_randomize(randomize, message):
    with pytest.raises(ipend.InvalidArgument, match=message):
        envs.CartPendulumVector(4, model=DOUBLE, randomize=randomize)


def test_a_drawn_model_that_is_not_valid_is_refused_naming_the_field_and_value():
    vec = envs.CartPendulumVector(3, model=DOUBLE, randomize={"cart.mass": (1.5e308, 1.5e308), "gravity": (1, 1)})
    with pytest.raises(ipend.InvalidArgument,
                       match=r"^randomize: copy 0 drew cart.mass = inf, gravity = 9.81, which is not a valid model: cart.mass: must be > 0, got inf"):
        vec.reset(seed=0)
    with pytest.raises(ipend.InvalidArgument, match="reset"):
        vec.step(np.ones(3, dtype=int))  # nothing was reset


def test_the_draws_are_the_documented_ones():
    """Shared generator: the k start states, then the (k, fields) factors lo + (hi - lo) U;
    after reset(seed=[...]) each copy draws its state, then its factors, from its own
    generator — also at an autoreset."""
    lo, hi = np.array([0.5, 0.9, 0.9]), np.array([2.0, 1.1, 1.1])
    rz = {"cart.mass": (0.5, 2.0), "links.*.mass": (0.9, 1.1)}
    base = np.array([1.5, 0.5, 0.75])
    vec = envs.CartPendulumVector(3, model=DOUBLE, randomize=rz, x_threshold=None, theta_threshold=None,
                                  max_episode_steps=1)
    obs, info = vec.reset(seed=8)
    rng = np.random.default_rng(8)
    assert np.array_equal(obs, rng.uniform(-0.05, 0.05, (3, 6)))
    values = base * (lo + (hi - lo) * rng.random((3, 3)))
    assert vec.randomized_fields == ["cart.mass", "links.1.mass", "links.2.mass"]
    for f, path in enumerate(vec.randomized_fields):
        assert np.array_equal(info["parameters"][path], values[:, f])
    obs, info = vec.reset(seed=[4, 5, 6])
    vec.step(np.ones(3, dtype=int))  # every copy truncates (max_episode_steps=1) ...
    obs2, _, _, _, info2 = vec.step(np.ones(3, dtype=int))  # ... and resets here
    for i, s in enumerate((4, 5, 6)):
        rng = np.random.default_rng(s)
        for o, inf in ((obs, info), (obs2, info2)):
            assert np.array_equal(o[i], rng.uniform(-0.05, 0.05, 6))
            v = base * (lo + (hi - lo) * rng.random(3))
            assert [inf["parameters"][p][i] for p in vec.randomized_fields] == list(v)
