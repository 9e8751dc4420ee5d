# SPDX-License-Identifier: MIT
"""The environments' swing-up task: its reward against the formula worked here, the ranking
"swing up and hold" > "hang still" and > random on the swing-up examples, the reward_fn hook, the
vector env's rewards equal to the single env's, and the task's defaults and argument checks."""

import math

import numpy as np
import pytest

import ipend
from ipend import envs

# The swing-up examples of docs/SWINGUP.md: model, T, dt, u_max, x_max.
EXAMPLES = [("quanser_ip02", 3.0, 0.02, 8.6, 0.35), ("bogdanov", 3.0, 0.02, 60.0, 1.0),
            ("triple_ilmenau", 3.0, 0.01, 40.0, 0.8)]


def test_the_reward_is_the_formula():
    model = ipend.models.load("double")
    env = envs.CartPendulum(model=model, task="swingup", action="continuous", force_mag=10.0)
    q_up = model.equilibrium("upright")["q"]
    # Upright, centred, at rest, no input: every factor is 1.
    z = np.concatenate([q_up, np.zeros(3)])[None, :]
    assert env._rewards(z, np.zeros(1))[0] == 1.0
    # Hanging: upright = mean((1 + cos(pi)) / 2) = 0.
    down = np.concatenate([model.equilibrium("downward")["q"], np.zeros(3)])[None, :]
    assert env._rewards(down, np.zeros(1))[0] == pytest.approx(0.0, abs=1e-15)
    # A state worked by hand: x = 1, theta1 = 0.5, theta2 = -1 (from upright), x_dot = 0.3,
    # theta1_dot = 2, theta2_dot = -6, u = 5 of 10.
    s = math.sqrt(-2 * math.log(0.1))
    tol = lambda x, m: math.exp(-0.5 * (s * x / m) ** 2)
    upright = ((1 + math.cos(0.5)) / 2 + (1 + math.cos(-1.0)) / 2) / 2
    centered = (1 + tol(1.0, 2.0)) / 2
    control = (4 + (1 - 0.5 ** 2)) / 5
    velocity = (1 + min(tol(2.0, 5.0), tol(-6.0, 5.0))) / 2
    z = np.array([[1.0, q_up[1] + 0.5, q_up[2] - 1.0, 0.3, 2.0, -6.0]])
    assert env._rewards(z, np.array([5.0]))[0] == pytest.approx(upright * centered * control * velocity, rel=1e-14)
    # tol is 0.1 at the margin, as dm_control's tolerance.
    assert tol(2.0, 2.0) == pytest.approx(0.1)
    rng = np.random.default_rng(3)
    r = env._rewards(rng.uniform(-5, 5, (1000, 6)), rng.uniform(-20, 20, 1000))
    assert np.all((r >= 0) & (r <= 1))
    assert env._rewards(np.full((1, 6), np.nan), np.zeros(1))[0] == 0.0


def episode_return(env, start, policy):
    obs, _ = env.reset(options={"state": start})
    total = 0.0
    for k in range(env.max_episode_steps):
        obs, r, terminated, truncated, _ = env.step(np.array([policy(k, obs)]))
        total += r
        if terminated or truncated:
            break
    return total


@pytest.mark.parametrize("name, T, dt, u_max, x_max", EXAMPLES)
def test_swinging_up_and_holding_scores_above_hanging_still_and_random(name, T, dt, u_max, x_max):
    model = ipend.models.load(name)
    plan = model.plan_trajectory(T, dt, u_max, x_max=x_max, hold=2.0)
    rows = plan["u"].shape[0]
    env = envs.CartPendulum(model=model, dt=dt, action="continuous", force_mag=u_max, task="swingup",
                            x_threshold=None, max_episode_steps=rows, reset_noise=0.0)
    n = model.links

    def swing_up(k, z):  # the plan's controller (docs/SWINGUP.md)
        e = z - plan["z"][k]
        e[1:n + 1] = (e[1:n + 1] + np.pi) % (2 * np.pi) - np.pi
        return float(np.clip(plan["u"][k] - plan["K"][k] @ e, -u_max, u_max))

    rng = np.random.default_rng(0)
    start = plan["z"][0]
    up = episode_return(env, start, swing_up)
    still = episode_return(env, start, lambda k, z: 0.0)
    rand = episode_return(env, start, lambda k, z: float(rng.uniform(-u_max, u_max)))
    # Hanging still earns ~0 (upright term 0); the swing-up earns most of the hold's 2 s.
    assert still < 0.01 * rows
    assert up > 5 * max(still, rand)
    assert up > 0.3 * rows


def test_reward_fn_replaces_the_task_reward_and_must_return_finite_numbers():
    seen = []

    def custom(z, u):
        seen.append((z.copy(), u.copy()))
        return -z[:, 0] ** 2

    env = envs.CartPendulum(task="swingup", reward_fn=custom, action="continuous")
    obs, _ = env.reset(seed=1)
    obs, r, *_ = env.step(np.array([3.0]))
    assert r == -obs[0] ** 2
    assert np.array_equal(seen[0][0][0], obs) and seen[0][1][0] == 3.0
    bad = envs.CartPendulum(reward_fn=lambda z, u: np.array([np.nan]))
    bad.reset(seed=1)
    with pytest.raises(ipend.InvalidArgument, match="reward_fn: must return 1 finite number"):
        bad.step(1)


def test_the_vector_env_gives_the_single_envs_rewards():
    model = ipend.models.load("double")
    kw = dict(model=model, dt=0.01, action="continuous", force_mag=20.0, task="swingup", max_episode_steps=40)
    vec = envs.CartPendulumVector(3, **kw)
    singles = [envs.CartPendulum(**kw) for _ in range(3)]
    obs, _ = vec.reset(seed=[4, 5, 6])
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=4 + i)
        assert np.array_equal(o, obs[i])
    rng = np.random.default_rng(2)
    for _ in range(60):  # past the truncation at 40: the autoreset step gives 0
        a = rng.uniform(-20, 20, 3)
        obs, r, te, tr, _ = vec.step(a)
        for i, e in enumerate(singles):
            if e._elapsed >= 40:
                o, _ = e.reset(seed=None, options={"state": obs[i]})
                assert r[i] == 0.0
                continue
            o, ri, *_ = e.step(np.array([a[i]]))
            assert np.array_equal(o, obs[i]) and ri == r[i]


def test_the_task_sets_the_defaults_and_is_checked():
    sw = envs.CartPendulum(task="swingup")
    assert sw.theta_threshold == math.inf and np.array_equal(sw._start[1:2], [sw.model.equilibrium("downward")["q"][1]])
    bal = envs.CartPendulum()
    assert bal.theta_threshold == pytest.approx(12 * 2 * math.pi / 360) and bal.task == "balance"
    given = envs.CartPendulum(task="swingup", start="upright", theta_threshold=0.5)
    assert given.theta_threshold == 0.5
    with pytest.raises(ipend.InvalidArgument, match="task: unknown value 'swing' \\(expected one of balance, swingup\\)"):
        envs.CartPendulum(task="swing")
    with pytest.raises(ipend.InvalidArgument, match="reward_fn: expected a callable"):
        envs.CartPendulumVector(2, reward_fn=3)
    # The balance task still pays 1 per step.
    bal.reset(seed=0)
    assert bal.step(1)[1] == 1.0
