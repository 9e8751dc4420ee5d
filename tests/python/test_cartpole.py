# SPDX-License-Identifier: MIT
"""CartPoleV1 against Gymnasium's CartPole-v1 equations, written here independently from
Gymnasium's gymnasium/envs/classic_control/cartpole.py (Barto, Sutton & Anderson 1983)."""

import math
import os

import numpy as np

import ipend
from ipend import envs
from conftest import MODELS


class GymnasiumCartPole:
    """Gymnasium's CartPole-v1 as Gymnasium writes it (with its 500-step TimeLimit)."""

    gravity, masscart, masspole, length, force_mag, tau = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
    total_mass = masspole + masscart
    polemass_length = masspole * length
    theta_threshold_radians = 12 * 2 * math.pi / 360
    x_threshold = 2.4

    def reset(self, seed=None):
        if seed is not None:  # gymnasium.utils.seeding.np_random
            self.np_random = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
        self.state = self.np_random.uniform(low=-0.05, high=0.05, size=(4,))
        self.steps_beyond_terminated = None
        self.elapsed = 0
        return np.array(self.state, dtype=np.float32)

    def accelerations(self, theta, theta_dot, force):
        costheta, sintheta = math.cos(theta), math.sin(theta)
        temp = (force + self.polemass_length * theta_dot**2 * sintheta) / self.total_mass
        thetaacc = (self.gravity * sintheta - costheta * temp) / (
            self.length * (4.0 / 3.0 - self.masspole * costheta**2 / self.total_mass))
        xacc = temp - self.polemass_length * thetaacc * costheta / self.total_mass
        return xacc, thetaacc

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = self.force_mag if action == 1 else -self.force_mag
        xacc, thetaacc = self.accelerations(theta, theta_dot, force)
        x = x + self.tau * x_dot
        x_dot = x_dot + self.tau * xacc
        theta = theta + self.tau * theta_dot
        theta_dot = theta_dot + self.tau * thetaacc
        self.state = (x, x_dot, theta, theta_dot)
        terminated = bool(x < -self.x_threshold or x > self.x_threshold
                          or theta < -self.theta_threshold_radians or theta > self.theta_threshold_radians)
        if not terminated:
            reward = 1.0
        elif self.steps_beyond_terminated is None:
            self.steps_beyond_terminated = 0
            reward = 1.0
        else:
            self.steps_beyond_terminated += 1
            reward = 0.0
        self.elapsed += 1
        return np.array(self.state, dtype=np.float32), reward, terminated, self.elapsed >= 500


def run_pair(seed, steps, reset_when_done):
    ours, theirs = envs.CartPoleV1(), GymnasiumCartPole()
    o1, _ = ours.reset(seed=seed)
    o2 = theirs.reset(seed=seed)
    assert o1.dtype == np.float32 and np.array_equal(o1, o2)
    actions = np.random.default_rng(seed + 100).integers(0, 2, steps)
    worst, episodes = 0.0, 1
    for a in actions:
        a1 = ours.step(int(a))
        a2 = theirs.step(int(a))
        worst = max(worst, float(np.max(np.abs(np.array(ours.state) - np.array(theirs.state)))))
        assert np.array_equal(a1[0], a2[0]) and a1[1:4] == a2[1:4]
        if reset_when_done and (a1[2] or a1[3]):
            assert np.array_equal(ours.reset()[0], theirs.reset())
            episodes += 1
    return worst, episodes


def test_cartpole_v1_reproduces_gymnasium():
    """500 random-action steps, resetting after each episode, and 500 steps of one episode
    (past termination: the pole falls over and swings, reward 0, truncated at 500)."""
    for seed in (0, 1, 42):
        worst, episodes = run_pair(seed, 500, reset_when_done=True)
        assert worst <= 1e-12 and episodes > 5
        worst, _ = run_pair(seed, 500, reset_when_done=False)
        assert worst <= 1e-12


def test_cartpole_v1_spaces_and_contract():
    env = envs.CartPoleV1(render_mode="rgb_array")
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and info == {}
    assert env.action_space.n == 2 and env.observation_space.shape == (4,)
    high = env.observation_space.high
    assert high[0] == np.float32(4.8) and high[2] == np.float32(2 * 12 * 2 * math.pi / 360)
    assert high[1] == np.finfo(np.float32).max
    img = env.render()
    assert img.shape == (400, 600, 3) and img.dtype == np.uint8


def test_library_model_agrees_with_the_gymnasium_equations():
    """examples/models/cartpole_gymnasium.json (a uniform 1 m pole, inertia about the pivot
    m (2l)²/3 = m l² 4/3) is Gymnasium's cart-pole: ipend's q̈ equals Gymnasium's (ẍ, θ̈) to
    1e-12 relative at random states, θ clockwise from up in both. Bit equality would need the
    same operations in the same order, which is why CartPoleV1 uses Gymnasium's formulas."""
    model = ipend.Model.from_file(os.path.join(MODELS, "cartpole_gymnasium.json"))
    gym = GymnasiumCartPole()
    rng = np.random.default_rng(9)
    worst = 0.0
    for _ in range(1000):
        theta, theta_dot, force = rng.uniform(-math.pi, math.pi), rng.uniform(-5, 5), rng.uniform(-10, 10)
        x, x_dot = rng.uniform(-2, 2), rng.uniform(-2, 2)
        qdd = model.forward_dynamics([x, theta], [x_dot, theta_dot], force)
        expect = np.array(gym.accelerations(theta, theta_dot, force))
        worst = max(worst, float(np.max(np.abs(qdd - expect) / np.maximum(1.0, np.abs(expect)))))
    assert worst <= 1e-12, worst
