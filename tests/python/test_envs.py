# SPDX-License-Identifier: MIT
"""The environments against the Gymnasium API contract (reset -> (obs, info), step -> (obs,
reward, terminated, truncated, info), spaces, seeding, render) and against the library's step."""

import math
import os

import numpy as np
import pytest

import ipend
from ipend import envs
from conftest import MODELS

DOUBLE = os.path.join(MODELS, "double.json")


def check_contract(env, steps=60, seed=5):
    obs, info = env.reset(seed=seed)
    assert isinstance(info, dict)
    assert env.observation_space.contains(obs), obs
    again, _ = env.reset(seed=seed)
    assert np.array_equal(obs, again), "reset(seed) is deterministic"
    other, _ = env.reset(seed=seed + 1)
    assert not np.array_equal(obs, other)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = []
    for _ in range(steps):
        out = env.step(env.action_space.sample())
        assert len(out) == 5
        obs, reward, terminated, truncated, info = out
        assert env.observation_space.contains(obs) or terminated, obs
        assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
        assert isinstance(info, dict)
        trace.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            assert env.observation_space.contains(obs)
    return np.array(trace)


@pytest.mark.parametrize("kind", ["discrete", "continuous"])
def test_cart_pendulum_contract(kind):
    env = envs.CartPendulum(model=DOUBLE, action=kind, render_mode="rgb_array")
    a = check_contract(env)
    env2 = envs.CartPendulum(model=DOUBLE, action=kind)
    assert np.array_equal(a, check_contract(env2)), "same seeds, same trajectory"
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (400, 600, 3)
    assert (img != 255).any() and (img == 255).any()
    assert env.action_space.contains(env.action_space.sample())
    if kind == "discrete":
        assert env.action_space.n == 2
    else:
        assert env.action_space.shape == (1,) and env.action_space.high[0] == 10.0


def test_cart_pendulum_is_the_library_step():
    """A step is model.step(z, ±force_mag, dt) (RK4 by default), bit for bit; substeps are
    repeated steps of dt/substeps; continuous actions are clipped."""
    model = ipend.Model.from_file(DOUBLE)
    for integrator, method in (("rk4", "rk4"), ("euler", "euler")):
        env = envs.CartPendulum(model=model, dt=0.01, integrator=integrator)
        z, _ = env.reset(seed=1)
        for action in (1, 0, 0, 1):
            nxt = env.step(action)[0]
            assert np.array_equal(nxt, model.step(z, 10.0 if action else -10.0, 0.01, method=method))
            z = nxt
    env = envs.CartPendulum(model=model, dt=0.02, substeps=4, action="continuous", force_mag=3.0)
    z, _ = env.reset(seed=2)
    nxt = env.step(np.array([7.5], dtype=np.float32))[0]
    expect = z
    for _ in range(4):
        expect = model.step(expect, 3.0, 0.005)
    assert np.array_equal(nxt, expect)


def test_cart_pendulum_termination_and_truncation():
    env = envs.CartPendulum(model=DOUBLE, max_episode_steps=1000)
    obs, _ = env.reset(seed=0)
    prev = obs
    for k in range(1000):
        obs, reward, terminated, truncated, _ = env.step(1)
        if terminated:
            break
        prev = obs
    assert terminated and reward == 1.0, "the pushed double pendulum falls"
    th = 12 * 2 * math.pi / 360

    def out(z):
        return abs(z[0]) > 2.4 or np.any(np.abs(z[1:3]) > th)

    assert out(obs) and not out(prev)
    assert env.step(1)[1] == 0.0, "no reward after termination"
    # Truncation: no limits, 7 steps.
    env = envs.CartPendulum(model=DOUBLE, x_threshold=None, theta_threshold=None, max_episode_steps=7)
    env.reset(seed=0)
    flags = [env.step(0)[2:4] for _ in range(7)]
    assert flags == [(False, False)] * 6 + [(False, True)]
    # The downward start hangs at θ = π (top frame) and a swing-up needs no angle limit.
    env = envs.CartPendulum(model=DOUBLE, start="downward", theta_threshold=None, reset_noise=0.0)
    z, _ = env.reset(seed=0)
    assert np.array_equal(z, [0, math.pi, math.pi, 0, 0, 0])


def test_termination_wraps_the_angle():
    """A link a whole turn (or several) from upright is upright: the threshold applies to the
    angle wrapped into [-pi, pi], so 2 pi + 0.01 goes on and 2 pi + 0.5 ends."""
    for turns in (1, -1, 3):
        for offset, ends in ((0.01, False), (-0.01, False), (0.5, True)):
            env = envs.CartPendulum(model=DOUBLE)
            env.reset(options={"state": [0, 2 * math.pi * turns + offset, 0, 0, 0, 0]})
            terminated = env.step(1)[2]
            assert terminated == ends, (turns, offset)
            # The vector env's own step (its C++ core) on the second link of copy 1.
            vec = envs.CartPendulumVector(2, model=DOUBLE)
            vec.reset(seed=0)
            z = np.zeros((2, 6))
            z[1, 2] = 2 * math.pi * turns + offset
            vec._core.reset(z)
            te = vec.step(np.ones(2, dtype=np.int64))[2]
            assert list(te) == [False, ends], (turns, offset)


def test_reset_options():
    env = envs.CartPendulum(model=DOUBLE)
    z, _ = env.reset(seed=0, options={"low": -0.001, "high": 0.001})
    assert np.all(np.abs(z) <= 0.001)
    z, _ = env.reset(options={"state": [0.1, 0.2, 0.3, 0, 0, 0]})
    assert np.array_equal(z, [0.1, 0.2, 0.3, 0, 0, 0])
    with pytest.raises(ipend.InvalidArgument, match="options"):
        env.reset(options={"low": 1.0, "high": -1.0})


def test_bad_arguments():
    with pytest.raises(ipend.InvalidArgument, match="^integrator: unknown value 'rk45'"):
        envs.CartPendulum(integrator="rk45")
    with pytest.raises(ipend.InvalidArgument, match="^dt: must be > 0"):
        envs.CartPendulum(dt=0.0)
    with pytest.raises(ipend.InvalidArgument, match="^num_envs"):
        envs.CartPendulumVector(0)
    env = envs.CartPendulum()
    with pytest.raises(ipend.InvalidArgument, match="reset"):
        env.step(0)
    env.reset(seed=0)
    for bad in (2, -1, 0.5, "left", [0, 1]):
        with pytest.raises(ipend.InvalidArgument, match="^action"):
            env.step(bad)


def test_vector_env_equals_single_envs():
    """Each copy of the vector env is a CartPendulum: same start states, same actions, same
    bits; threads = 1 and 2 agree (no limits: no copy ends, so none resets)."""
    n = 37
    free = dict(model=DOUBLE, x_threshold=None, theta_threshold=None)
    vec = envs.CartPendulumVector(n, threads=2, **free)
    vec1 = envs.CartPendulumVector(n, threads=1, **free)
    obs, _ = vec.reset(seed=4)
    obs1, _ = vec1.reset(seed=4)
    assert obs.shape == (n, 6) and np.array_equal(obs, obs1)
    singles = [envs.CartPendulum(**free) for _ in range(n)]
    for env, z in zip(singles, obs):
        env.reset(options={"state": z})
    rng = np.random.default_rng(0)
    for _ in range(40):
        actions = rng.integers(0, 2, n)
        o, r, te, tr, info = vec.step(actions)
        o1 = vec1.step(actions)[0]
        assert np.array_equal(o, o1)
        for i, env in enumerate(singles):
            s = env.step(int(actions[i]))
            assert np.array_equal(s[0], o[i]) and s[2] == te[i] and s[3] == tr[i]
        assert r.dtype == np.float64 and te.dtype == bool and tr.dtype == bool and isinstance(info, dict)
        assert vec.observation_space.contains(o) and vec.single_observation_space.contains(o[0])
    assert vec.action_space.contains(vec.action_space.sample())


def test_vector_env_autoreset_next_step():
    """Gymnasium's next-step autoreset: the step after a copy ends returns its new start state
    with reward 0, terminated = truncated = False, and ignores that copy's action."""
    n = 64
    vec = envs.CartPendulumVector(n, model=DOUBLE, max_episode_steps=40)
    vec.reset(seed=1)
    ended_once = False
    for k in range(120):
        o, r, te, tr, _ = vec.step(np.ones(n, dtype=np.int64))
        done = te | tr
        if done.any():
            ended_once = True
            o2, r2, te2, tr2, _ = vec.step(np.ones(n, dtype=np.int64))
            assert np.all(r2[done] == 0.0) and not te2[done].any() and not tr2[done].any()
            assert np.all(np.abs(o2[done]) <= 0.05), "a fresh start state near upright"
            assert np.all(r2[~done] == 1.0)
            # Those copies go on from the start state they returned: the next step is a
            # CartPendulum's step from it, bit for bit.
            o3 = vec.step(np.ones(n, dtype=np.int64))[0]
            for i in np.flatnonzero(done):
                single = envs.CartPendulum(model=DOUBLE)
                single.reset(options={"state": o2[i]})
                assert np.array_equal(single.step(1)[0], o3[i]), f"copy {i} after its reset"
            break
    assert ended_once
    # Truncation counts steps per copy: with no termination every copy truncates at step 40.
    vec = envs.CartPendulumVector(5, model=DOUBLE, x_threshold=None, theta_threshold=None, max_episode_steps=40)
    vec.reset(seed=0)
    flags = [vec.step(np.zeros(5, dtype=int))[3].all() for _ in range(81)]
    assert [k for k, f in enumerate(flags) if f] == [39, 80]


def test_vector_env_bad_actions():
    """The vector env checks its actions in C++ with CartPendulum's messages; nothing is
    stepped by a refused call."""
    vec = envs.CartPendulumVector(4, model=DOUBLE)
    z, _ = vec.reset(seed=2)
    for bad in (np.array([0, 1, 2, 0]), np.zeros(3, dtype=int), np.zeros(4), np.zeros((2, 2), dtype=int), "left"):
        with pytest.raises(ipend.InvalidArgument, match=r"^action: expected 4 integer\(s\) in \{0, 1\}"):
            vec.step(bad)
    assert np.array_equal(vec._z, z), "a refused step leaves the states alone"
    other = envs.CartPendulumVector(4, model=DOUBLE)
    other.reset(seed=2)
    # Any integer dtype is an action: int32 and uint8 step as int64 does.
    assert np.array_equal(vec.step(np.array([0, 1, 1, 0], dtype=np.int32))[0],
                          other.step(np.array([0, 1, 1, 0], dtype=np.uint8))[0])
    cont = envs.CartPendulumVector(2, model=DOUBLE, action="continuous")
    cont.reset(seed=0)
    with pytest.raises(ipend.InvalidArgument, match="^action: must be finite"):
        cont.step(np.array([0.0, np.nan]))
    with pytest.raises(ipend.InvalidArgument, match=r"^action: expected 2 real number\(s\)"):
        cont.step(np.array(["a", "b"]))


def test_vector_env_continuous():
    vec = envs.CartPendulumVector(3, model=DOUBLE, action="continuous", force_mag=2.0, dt=0.01)
    z, _ = vec.reset(seed=0)
    model = ipend.Model.from_file(DOUBLE)
    o = vec.step(np.array([[5.0], [-1.0], [0.5]]))[0]
    for i, u in enumerate((2.0, -1.0, 0.5)):
        assert np.array_equal(o[i], model.step(z[i], u, 0.01))
    with pytest.raises(ipend.InvalidArgument, match="^action"):
        vec.step(np.zeros(2))


def test_gymnasium_checker_when_installed():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    check_env(envs.CartPendulum(model=DOUBLE), skip_render_check=True)
    check_env(envs.CartPoleV1(), skip_render_check=True)
    wrapped = gym.wrappers.TimeLimit(envs.CartPendulum(model=DOUBLE), max_episode_steps=10)
    wrapped.reset(seed=0)


def test_render_draws_the_state():
    """The link drawn leans the way θ says (top/cw: θ > 0 leans right) and the cart sits at x."""
    env = envs.CartPendulum(model=os.path.join(MODELS, "cartpole_gymnasium.json"), render_mode="rgb_array")
    for theta, side in ((0.6, 1), (-0.6, -1)):
        env.reset(options={"state": [0.5, theta, 0.0, 0.0]})
        img = env.render()
        link = np.all(img == (202, 152, 101), axis=2)
        cart = np.all(img == (0, 0, 0), axis=2)
        cart[200, :] = False  # the rail
        ys, xs = np.nonzero(link)
        cy, cx = np.nonzero(cart)
        assert xs.size > 100 and cx.size > 100
        assert np.all(ys <= 205) and ys.mean() < 180, "the link rises from the rail (5 px wide)"
        assert np.sign(xs.mean() - cx.mean()) == side
        assert cx.mean() > 300, "x = 0.5 m is right of the centre"


def test_vector_env_per_copy_seeds():
    """reset(seed=[s_0, ...]) gives copy i its own generator: its start state is the start
    equilibrium plus default_rng(s_i).uniform(-0.05, 0.05, 2n+2), whatever the other seeds."""
    vec = envs.CartPendulumVector(3, model=DOUBLE)
    obs, _ = vec.reset(seed=[10, 11, 12])
    for i, s in enumerate((10, 11, 12)):
        assert np.array_equal(obs[i], np.zeros(6) + np.random.default_rng(s).uniform(-0.05, 0.05, 6))
    assert np.array_equal(obs[1], envs.CartPendulum(model=DOUBLE).reset(seed=11)[0]), "a CartPendulum's start"
    other, _ = vec.reset(seed=[10, 99, 12])
    assert np.array_equal(other[[0, 2]], obs[[0, 2]]) and not np.array_equal(other[1], obs[1])
    one, _ = vec.reset(seed=10)  # an integer seeds one generator for every copy again
    assert np.array_equal(one, np.random.default_rng(10).uniform(-0.05, 0.05, (3, 6)))
    for bad in ([1, 2], [1, 2, "x"], 1.5, -1):
        with pytest.raises(ipend.InvalidArgument, match=r"^seed: expected None, an integer >= 0 or a list of 3"):
            vec.reset(seed=bad)


def test_vector_env_reset_mask_and_state_options():
    free = dict(model=DOUBLE, x_threshold=None, theta_threshold=None, max_episode_steps=4)
    vec = envs.CartPendulumVector(4, **free)
    start = np.arange(24, dtype=float).reshape(4, 6) / 100
    obs, _ = vec.reset(options={"state": start})
    assert np.array_equal(obs, start)
    obs, _ = vec.reset(options={"state": start[2]})  # one state for every copy
    assert np.array_equal(obs, np.tile(start[2], (4, 1)))
    stepped = vec.step(np.ones(4, dtype=int))[0]
    mask = np.array([False, True, False, True])
    obs, _ = vec.reset(seed=0, options={"reset_mask": mask, "state": start})
    assert np.array_equal(obs[mask], start[mask]) and np.array_equal(obs[~mask], stepped[~mask])
    # The copies reset by the mask count their steps from 0: they truncate one step later.
    flags = [vec.step(np.ones(4, dtype=int))[3] for _ in range(4)]
    assert list(flags[2]) == [True, False, True, False] and list(flags[3]) == [False, True, False, True]
    with pytest.raises(ipend.InvalidArgument, match=r"^options\['reset_mask'\]: expected a bool array of shape \(4,\)"):
        vec.reset(options={"reset_mask": [True, False, True, False]})
    with pytest.raises(ipend.InvalidArgument, match=r"^options\['state'\]: expected 6 or \(4, 6\) finite numbers"):
        vec.reset(options={"state": np.zeros((3, 6))})
    fresh = envs.CartPendulumVector(4, **free)
    with pytest.raises(ipend.InvalidArgument, match=r"^options\['reset_mask'\]: the first reset resets every copy"):
        fresh.reset(options={"reset_mask": mask})


def test_unknown_reset_options_are_refused():
    for env, allowed in ((envs.CartPendulum(model=DOUBLE), "'state', 'low', 'high'"),
                         (envs.CartPoleV1(), "'low', 'high'"),
                         (envs.CartPendulumVector(2, model=DOUBLE), "'state', 'reset_mask', 'low', 'high'")):
        with pytest.raises(ipend.InvalidArgument, match=rf"^options: unknown key 'lo' \(expected {allowed}\)"):
            env.reset(options={"lo": 1})
    with pytest.raises(ipend.InvalidArgument, match="^options: 'state' is an exact start"):
        envs.CartPendulum(model=DOUBLE).reset(options={"state": np.zeros(6), "low": -1})


def test_vector_env_metadata_uses_the_autoreset_mode_enum():
    mode = envs.CartPendulumVector(2, model=DOUBLE).metadata["autoreset_mode"]
    assert mode is envs.AutoresetMode.NEXT_STEP and mode.value == "NextStep"
    if envs.HAVE_GYMNASIUM and hasattr(envs._gym_vector, "AutoresetMode"):
        assert mode is envs._gym_vector.AutoresetMode.NEXT_STEP


def test_gymnasium_path_with_a_stand_in_module(monkeypatch):
    """Gymnasium is not in Debian: a stand-in `gymnasium` module (Env, spaces, vector.VectorEnv,
    vector.AutoresetMode, register) checks that envs.py derives from its classes, uses its enum
    and registers the ids whose entry points make working environments."""
    import enum
    import importlib
    import sys
    import types

    gym = types.ModuleType("gymnasium")
    spaces = types.ModuleType("gymnasium.spaces")
    vector = types.ModuleType("gymnasium.vector")

    class StandInEnv(envs.Env):
        pass

    class StandInVectorEnv(envs.VectorEnv):
        pass

    class StandInMode(enum.Enum):
        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"

    registered = {}
    gym.Env, gym.registry, gym.spaces, gym.vector = StandInEnv, {}, spaces, vector
    gym.register = lambda id, entry_point, kwargs, **extra: registered.__setitem__(id, (entry_point, kwargs, extra))
    spaces.Box, spaces.Discrete, spaces.MultiDiscrete = envs.Box, envs.Discrete, envs.MultiDiscrete
    vector.VectorEnv, vector.AutoresetMode = StandInVectorEnv, StandInMode
    for name, module in (("gymnasium", gym), ("gymnasium.spaces", spaces), ("gymnasium.vector", vector)):
        monkeypatch.setitem(sys.modules, name, module)
    try:
        stand_in = importlib.reload(envs)
        assert stand_in.HAVE_GYMNASIUM
        assert issubclass(stand_in.CartPendulum, StandInEnv) and issubclass(stand_in.CartPoleV1, StandInEnv)
        assert issubclass(stand_in.CartPendulumVector, StandInVectorEnv)
        assert stand_in.CartPendulumVector(2, model=DOUBLE).metadata["autoreset_mode"] is StandInMode.NEXT_STEP
        assert sorted(registered) == ["ipend/CartPendulum-v0", "ipend/CartPole-v1", "ipend/DoublePendulum-v0",
                                      "ipend/DoublePendulumSwingup-v0"]
        for env_id, (entry, kwargs, extra) in registered.items():
            module, name = entry.split(":")
            env = getattr(importlib.import_module(module), name)(**kwargs)
            obs, _ = env.reset(seed=0)
            assert env.step(env.action_space.sample())[0].shape == obs.shape, env_id
            if extra:
                module, name = extra["vector_entry_point"].split(":")
                vec = getattr(importlib.import_module(module), name)(3, **kwargs)
                assert vec.reset(seed=0)[0].shape == (3,) + obs.shape
        swing = stand_in.CartPendulum(**registered["ipend/DoublePendulumSwingup-v0"][1])
        z, _ = swing.reset(seed=0)
        assert abs(z[1] - math.pi) < 0.06 and abs(z[2] - math.pi) < 0.06, "it starts hanging down"
        assert swing.task == "swingup" and swing.theta_threshold == math.inf
    finally:
        monkeypatch.undo()
        importlib.reload(envs)
    assert not envs.HAVE_GYMNASIUM or "gymnasium" in sys.modules


def test_gymnasium_make_when_installed():
    gym = pytest.importorskip("gymnasium")
    env = gym.make("ipend/CartPole-v1")
    env.reset(seed=0)
    vec = envs.CartPendulumVector(2, model=DOUBLE)
    assert isinstance(vec, gym.vector.VectorEnv)


def test_numpy_integer_arguments():
    env = envs.CartPendulum(model=DOUBLE, max_episode_steps=np.int64(3), substeps=np.int32(2),
                            x_threshold=None, theta_threshold=None)
    env.reset(seed=0)
    assert [env.step(1)[3] for _ in range(3)] == [False, False, True]
    vec = envs.CartPendulumVector(np.int64(4), model=DOUBLE, max_episode_steps=np.int64(2),
                                  threads=np.int64(1), x_threshold=None, theta_threshold=None)
    assert vec.num_envs == 4 and type(vec.num_envs) is int
    vec.reset(seed=np.int64(1))
    assert [bool(vec.step(np.ones(4, dtype=int))[3].all()) for _ in range(2)] == [False, True]


def test_environment_argument_messages():
    for make in (lambda **k: envs.CartPendulum(model=DOUBLE, **k), lambda **k: envs.CartPendulumVector(2, model=DOUBLE, **k)):
        with pytest.raises(ipend.InvalidArgument, match="^reset_noise: must be >= 0 and finite, got None"):
            make(reset_noise=None)
        with pytest.raises(ipend.InvalidArgument, match="^render_mode: expected None or 'rgb_array', got 'human'"):
            make(render_mode="human")
        assert make(dt=0.01).metadata["render_fps"] == 100 and make().metadata["render_fps"] == 50
        assert make(dt=0.03).metadata["render_fps"] == pytest.approx(100 / 3)
    assert envs.CartPendulum.metadata["render_fps"] == 50, "the class's metadata is left alone"
    vec = envs.CartPendulumVector(3, model=DOUBLE)
    assert "object at" not in repr(vec.action_space) and "2" in repr(vec.action_space)


def test_a_diverged_episode_says_so():
    """θ̇ = 1e200 overflows in one step: the state is no longer finite, the step terminates; the
    next step says the episode diverged (not `row 0: z[0]: must be finite`)."""
    env = envs.CartPendulum(model=DOUBLE)
    env.reset(options={"state": [0, 0, 0, 0, 1e200, 0]})
    obs, _, terminated, _, _ = env.step(1)
    assert terminated and not np.all(np.isfinite(obs))
    with pytest.raises(ipend.InvalidArgument,
                       match=r"^step: the episode diverged \(the state is no longer finite since step 1\): call reset\(\)"):
        env.step(1)
    env.reset(seed=0)
    assert np.all(np.isfinite(env.step(1)[0])), "reset() recovers"
    # In the vector env the diverged copy terminates and resets at the next step, as any other.
    vec = envs.CartPendulumVector(3, model=DOUBLE)
    vec.reset(options={"state": np.array([[0, 0, 0, 0, 1e200, 0], [0] * 6, [0] * 6], dtype=float)})
    obs, _, te, _, _ = vec.step(np.ones(3, dtype=int))
    assert list(te) == [True, False, False] and not np.all(np.isfinite(obs[0]))
    obs, reward, te, _, _ = vec.step(np.ones(3, dtype=int))
    assert np.all(np.abs(obs[0]) <= 0.05) and reward[0] == 0.0 and not te.any()
