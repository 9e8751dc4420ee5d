# SPDX-License-Identifier: MIT
"""Gymnasium-style environments of a cart carrying n links (docs/PYTHON.md).

- CartPendulum: any model, RK4 or semi-implicit Euler, discrete (±force_mag) or continuous
  actions, terminated when the cart or a link leaves its threshold, truncated after
  max_episode_steps.
- CartPoleV1: Gymnasium's CartPole-v1, its equations as Gymnasium writes them (same
  trajectories, observations, rewards, terminations, truncation at 500 steps).
- CartPendulumVector: num_envs copies of CartPendulum stepped by one C++ call (GIL released,
  `threads` cores), auto-reset as Gymnasium's vector environments do (next-step mode).

With Gymnasium installed the environments derive from gymnasium.Env and use its spaces, so its
wrappers apply; without it, the minimal Box, Discrete and MultiDiscrete below stand in.
"""

import enum
import math
import os
import threading

import numpy as np

from . import _ipend
from ._ipend import InvalidArgument, Model

try:  # pragma: no cover - depends on the machine
    import gymnasium as _gym
    from gymnasium import spaces as _spaces
    from gymnasium import vector as _gym_vector

    Env = _gym.Env
    VectorEnv = _gym_vector.VectorEnv
    Box, Discrete, MultiDiscrete = _spaces.Box, _spaces.Discrete, _spaces.MultiDiscrete
    HAVE_GYMNASIUM = True
except ImportError:
    HAVE_GYMNASIUM = False

    class _Space:
        """What Box and Discrete share: a seeded generator (Gymnasium's Space.seed, np_random)."""

        def __init__(self, seed=None):
            self._np_random = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._np_random = np.random.default_rng(seed)
            return [seed]

        @property
        def np_random(self):
            return self._np_random

    class Box(_Space):
        """A box of R^shape between low and high (Gymnasium's Box, the parts ipend needs)."""

        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            super().__init__(seed)
            self.dtype = np.dtype(dtype)
            if shape is None:
                shape = np.shape(low) if np.ndim(low) else np.shape(high)
            self.shape = tuple(int(s) for s in shape)
            self.low = np.broadcast_to(np.asarray(low, self.dtype), self.shape).copy()
            self.high = np.broadcast_to(np.asarray(high, self.dtype), self.shape).copy()

        def sample(self):
            """Uniform where both bounds are finite, normal where neither, exponential beside
            the finite bound of a half-open interval (as Gymnasium samples)."""
            lo, hi = self.low.astype(np.float64), self.high.astype(np.float64)
            rng = self._np_random
            x = np.empty(self.shape)
            both = np.isfinite(lo) & np.isfinite(hi)
            none = ~np.isfinite(lo) & ~np.isfinite(hi)
            lower = np.isfinite(lo) & ~np.isfinite(hi)
            upper = ~np.isfinite(lo) & np.isfinite(hi)
            x[both] = rng.uniform(lo[both], hi[both])
            x[none] = rng.normal(size=int(none.sum()))
            x[lower] = lo[lower] + rng.exponential(size=int(lower.sum()))
            x[upper] = hi[upper] - rng.exponential(size=int(upper.sum()))
            return x.astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return bool(
                x.shape == self.shape
                and np.can_cast(x.dtype, self.dtype, "same_kind")
                and np.all(x >= self.low)
                and np.all(x <= self.high)
            )

        __contains__ = contains

        def __repr__(self):
            return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    class Discrete(_Space):
        """{start, ..., start + n - 1} (Gymnasium's Discrete)."""

        def __init__(self, n, seed=None, start=0):
            super().__init__(seed)
            self.n = int(n)
            self.start = int(start)
            self.shape = ()
            self.dtype = np.dtype(np.int64)

        def sample(self):
            return np.int64(self.start + self._np_random.integers(self.n))

        def contains(self, x):
            if isinstance(x, (bool, np.bool_)):
                return False
            if isinstance(x, (int, np.integer)):
                v = int(x)
            elif isinstance(x, np.ndarray) and x.shape == () and x.dtype.kind in "iu":
                v = int(x)
            else:
                return False
            return self.start <= v < self.start + self.n

        __contains__ = contains

        def __repr__(self):
            return f"Discrete({self.n})"

    class MultiDiscrete:
        """A vector of Discrete(nvec[i]) (Gymnasium's MultiDiscrete, start 0)."""

        def __init__(self, nvec, seed=None):
            self.nvec = np.asarray(nvec, dtype=np.int64)
            self.shape = self.nvec.shape
            self.dtype = np.dtype(np.int64)
            self._np_random = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._np_random = np.random.default_rng(seed)
            return [seed]

        def sample(self):
            return self._np_random.integers(self.nvec).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return bool(
                x.shape == self.shape and x.dtype.kind in "iu" and np.all((x >= 0) & (x < self.nvec))
            )

        __contains__ = contains

        def __repr__(self):
            return f"MultiDiscrete({self.nvec})"

    class Env:
        """The parts of gymnasium.Env the environments use: np_random, seeding by reset."""

        metadata = {"render_modes": []}
        render_mode = None
        spec = None
        _np_random = None

        @property
        def np_random(self):
            if self._np_random is None:
                self._np_random = np.random.default_rng()
            return self._np_random

        @property
        def unwrapped(self):
            return self

        def reset(self, *, seed=None, options=None):
            # gymnasium.utils.seeding.np_random(seed): Generator(PCG64(SeedSequence(seed))).
            if seed is not None:
                self._np_random = np.random.default_rng(seed)

        def close(self):
            pass

    class VectorEnv:
        """The parts of gymnasium.vector.VectorEnv the vector environment uses."""

        metadata = {"render_modes": []}
        render_mode = None
        spec = None

        @property
        def unwrapped(self):
            return self

        def close(self):
            pass

        def __repr__(self):
            return f"{type(self).__name__}(num_envs={self.num_envs})"


class _AutoresetMode(enum.Enum):
    """Gymnasium's gymnasium.vector.AutoresetMode (≥ 1.1), with its values, where Gymnasium is
    not installed or older."""

    NEXT_STEP = "NextStep"
    SAME_STEP = "SameStep"
    DISABLED = "Disabled"


AutoresetMode = getattr(_gym_vector, "AutoresetMode", _AutoresetMode) if HAVE_GYMNASIUM else _AutoresetMode


# Gymnasium's Cart-pole: cart 1 kg, a uniform pole of 0.1 kg and full length 1 m (half-length
# 0.5), g = 9.8, top/cw (θ clockwise from up, as Gymnasium's θ). Same as
# examples/models/cartpole_gymnasium.json.
CARTPOLE_MODEL = {
    "gravity": 9.8,
    "frame": {"reference": "top", "direction": "cw"},
    "cart": {"mass": 1.0},
    "links": [{"mass": 0.1, "length": 1.0}],
}


def _shown(x):
    """x's repr on one line of at most 60 characters, for a message (a numpy array's repr spans
    lines)."""
    r = " ".join(repr(x).split())
    return r if len(r) <= 60 else r[:57] + "..."


def _is_real(x):
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def _is_integer(x, low, high):
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)) and low <= x <= high


def _as_model(model):
    if model is None:
        return Model.from_dict(CARTPOLE_MODEL)
    if isinstance(model, Model):
        return model
    if isinstance(model, dict):
        return Model.from_dict(model)
    if isinstance(model, (str, os.PathLike)):
        return Model.from_file(model)
    raise InvalidArgument(f"model: expected an ipend.Model, a dict or a file path, got {type(model).__name__}")


def _check_options(options, allowed):
    """options is None or a dict whose keys are among `allowed` (a key that is not is refused:
    a typo such as "lo" would otherwise be ignored)."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise InvalidArgument(f"options: expected a dict, got {type(options).__name__}")
    for key in options:
        if key not in allowed:
            raise InvalidArgument(f"options: unknown key {_shown(key)} (expected {', '.join(repr(a) for a in allowed)})")


def _reset_bounds(options, low, high):
    """Gymnasium's classic-control convention: options may give "low" and "high"."""
    if options is None:
        return low, high
    if not isinstance(options, dict):
        raise InvalidArgument(f"options: expected a dict, got {type(options).__name__}")
    low = options.get("low", low)
    high = options.get("high", high)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(np.asarray(low) <= high)):
        raise InvalidArgument(f"options: need finite low <= high, got low {_shown(low)}, high {_shown(high)}")
    return low, high


def _start_states(state, count, nz, name):
    """Exact start states from options["state"]: (nz,) for every copy or (count, nz), finite;
    a new (count, nz) float64 array."""
    try:
        z = np.array(state, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidArgument(f"{name}: expected {nz} finite numbers (or ({count}, {nz})), got {_shown(state)}") from None
    if z.shape == (nz,):
        z = np.tile(z, (count, 1))
    if z.shape != (count, nz) or not np.all(np.isfinite(z)):
        shape = f"{nz} finite numbers" if count == 1 else f"{nz} or ({count}, {nz}) finite numbers"
        raise InvalidArgument(f"{name}: expected {shape}, got {_shown(state)}")
    return np.ascontiguousarray(z)


def render_frame(points, x_threshold, width=600, height=400, reach=None):
    """An RGB image (height, width, 3) uint8 of the cart at points[0] and the links through
    points[1:], the rail at y = 0, to scale (the track ±x_threshold fills 5/6 of the width)."""
    img = np.full((height, width, 3), 255, np.uint8)
    points = np.asarray(points, dtype=np.float64)
    reach = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))) if reach is None else reach
    scale = min(width / (2.4 * max(x_threshold, 1e-9)), 0.42 * height / max(reach, 1e-9))
    cx, cy = width / 2.0, height / 2.0

    def px(p):
        return cx + p[0] * scale, cy - p[1] * scale

    ys, xs = np.mgrid[0:height, 0:width]
    img[int(cy), :] = (0, 0, 0)  # the rail
    cart = px(points[0])
    cw, ch = 50.0, 30.0
    inside = (np.abs(xs - cart[0]) <= cw / 2) & (np.abs(ys - cart[1]) <= ch / 2)
    img[inside] = (0, 0, 0)
    colors = [(202, 152, 101), (101, 152, 202), (152, 202, 101)]
    for i in range(len(points) - 1):
        a, b = np.array(px(points[i])), np.array(px(points[i + 1]))
        d = b - a
        L2 = max(float(d @ d), 1e-12)
        t = np.clip(((xs - a[0]) * d[0] + (ys - a[1]) * d[1]) / L2, 0.0, 1.0)
        dist2 = (xs - a[0] - t * d[0]) ** 2 + (ys - a[1] - t * d[1]) ** 2
        img[dist2 <= 25.0] = colors[i % len(colors)]
    for p in points[:-1]:
        q = px(p)
        img[(xs - q[0]) ** 2 + (ys - q[1]) ** 2 <= 16.0] = (129, 132, 203)
    return img


TASK_DEFAULT = type("TaskDefault", (), {"__repr__": lambda self: "TASK_DEFAULT"})()
"""The default of theta_threshold: 12° for task="balance", None (no limit) for "swingup"."""

_GAUSSIAN_SCALE = math.sqrt(-2.0 * math.log(0.1))  # tolerance(): 0.1 at the margin


def _tolerance_gaussian(x, margin):
    """dm_control's rewards.tolerance(x, bounds=(0, 0), margin, sigmoid="gaussian",
    value_at_margin=0.1): exp(-½ (s x/margin)²) with s = sqrt(-2 ln 0.1), 1 at x = 0."""
    return np.exp(-0.5 * (_GAUSSIAN_SCALE * x / margin) ** 2)


def swingup_reward(z, u, q_up, force_mag):
    """The swing-up task's reward in [0, 1] of states z (B, 2n+2) after inputs u (B,), the
    dm_control cartpole "smooth" reward for every link (Tassa et al. 2018):

        upright · centered · small_control · small_velocity, with
        upright        = mean_i (1 + cos(θ_i − θ_i,up)) / 2       (1 upright, 0 hanging)
        centered       = (1 + tol(x, 2 m)) / 2
        small_control  = (4 + max(0, 1 − (u / force_mag)²)) / 5
        small_velocity = (1 + min_i tol(θ̇_i, 5 rad/s)) / 2,

    tol(x, m) = exp(−½ (s x / m)²), s = sqrt(−2 ln 0.1) (0.1 at the margin m). θ are the model's
    angle coordinates and θ_up the upright equilibrium's; a state that is not finite gets 0."""
    z = np.asarray(z, dtype=np.float64)
    n = len(q_up) - 1
    x, th, thd = z[:, 0], z[:, 1:n + 1], z[:, n + 2:]
    upright = np.mean((1.0 + np.cos(th - np.asarray(q_up)[1:])) / 2.0, axis=1)
    centered = (1.0 + _tolerance_gaussian(x, 2.0)) / 2.0
    small_control = (4.0 + np.maximum(0.0, 1.0 - (np.asarray(u, dtype=np.float64) / force_mag) ** 2)) / 5.0
    small_velocity = (1.0 + np.min(_tolerance_gaussian(thd, 5.0), axis=1)) / 2.0
    r = upright * centered * small_control * small_velocity
    return np.where(np.all(np.isfinite(z), axis=1), r, 0.0)


class _CartPendulumBase:
    """What CartPendulum and CartPendulumVector share: the model, the step and its options."""

    def _setup(self, model, dt, integrator, substeps, action, force_mag, x_threshold,
               theta_threshold, max_episode_steps, start, reset_noise, task="balance", reward_fn=None):
        self._setup_task(task, reward_fn)
        # The task's defaults: balance from upright within 12°; swing up from hanging, no angle limit.
        if start is None:
            start = "downward" if task == "swingup" else "upright"
        if theta_threshold is TASK_DEFAULT:
            theta_threshold = None if task == "swingup" else 12 * 2 * math.pi / 360
        self.model = _as_model(model)
        if not (isinstance(integrator, str) and integrator in ("rk4", "euler")):
            raise InvalidArgument(f"integrator: unknown value {_shown(integrator)} (expected one of rk4, euler)")
        if not (isinstance(action, str) and action in ("discrete", "continuous")):
            raise InvalidArgument(f"action: unknown value {_shown(action)} (expected one of discrete, continuous)")
        if not isinstance(start, str):
            raise InvalidArgument(f"start: expected an equilibrium name, got {_shown(start)}")
        for name, value in (("dt", dt), ("force_mag", force_mag)):
            if not (_is_real(value) and math.isfinite(value) and value > 0):
                raise InvalidArgument(f"{name}: must be > 0 and finite, got {_shown(value)}")
        if not _is_integer(substeps, 1, 2**31 - 1):
            raise InvalidArgument(f"substeps: must be an integer from 1 to 2147483647, got {_shown(substeps)}")
        for name, value in (("x_threshold", x_threshold), ("theta_threshold", theta_threshold)):
            if value is not None and not (_is_real(value) and value > 0):
                raise InvalidArgument(f"{name}: must be > 0 or None (no limit), got {_shown(value)}")
        if max_episode_steps is not None and not _is_integer(max_episode_steps, 1, 2**63 - 1):
            raise InvalidArgument(f"max_episode_steps: must be an integer >= 1 or None, got {_shown(max_episode_steps)}")
        if not (_is_real(reset_noise) and reset_noise >= 0 and math.isfinite(reset_noise)):
            raise InvalidArgument(f"reset_noise: must be >= 0 and finite, got {_shown(reset_noise)}")
        # numpy integers and reals become Python ones (the C++ core takes those).
        self.dt, self.integrator, self.substeps = float(dt), integrator, int(substeps)
        self.action_type, self.force_mag = action, float(force_mag)
        self.x_threshold = math.inf if x_threshold is None else float(x_threshold)
        self.theta_threshold = math.inf if theta_threshold is None else float(theta_threshold)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.reset_noise = float(reset_noise)
        # One frame per env step: render_fps = 1/dt (an int when it is one: 50 at dt = 0.02).
        fps = 1.0 / self.dt
        self.metadata = dict(type(self).metadata, render_fps=int(fps) if fps == int(fps) else fps)
        nv = self.model.nv
        self._q_up = np.ascontiguousarray(self.model.equilibrium("upright")["q"])
        self._start = np.concatenate([self.model.equilibrium(start)["q"], np.zeros(nv)])
        self._single_obs = Box(-np.inf, np.inf, shape=(2 * nv,), dtype=np.float64)
        if action == "discrete":
            self._single_action = Discrete(2)
        else:
            self._single_action = Box(-self.force_mag, self.force_mag, shape=(1,), dtype=np.float32)

    def _setup_task(self, task, reward_fn):
        if not (isinstance(task, str) and task in ("balance", "swingup")):
            raise InvalidArgument(f"task: unknown value {_shown(task)} (expected one of balance, swingup)")
        if reward_fn is not None and not callable(reward_fn):
            raise InvalidArgument(f"reward_fn: expected a callable reward_fn(z, u) or None, got {_shown(reward_fn)}")
        self.task, self.reward_fn = task, reward_fn

    def _rewards(self, z, u):
        """The reward of each row of z (B, 2n+2), the states after the step, under the inputs u
        (B,): reward_fn(z, u) when given, else the task's (swingup_reward, or 1 for balance)."""
        if self.reward_fn is not None:
            r = np.asarray(self.reward_fn(z, u), dtype=np.float64).reshape(-1)
            if r.shape != (z.shape[0],) or not np.all(np.isfinite(r)):
                raise InvalidArgument(f"reward_fn: must return {z.shape[0]} finite number(s), got {_shown(r)}")
            return r
        if self.task == "balance":
            return np.ones(z.shape[0])
        return swingup_reward(z, u, self._q_up, self.force_mag)

    def _inputs(self, actions, count):
        """The model inputs u (count,) for the actions: ∓force_mag for 0/1, or the continuous
        action clipped to ±force_mag."""
        a = np.asarray(actions)
        if self.action_type == "discrete":
            if a.dtype.kind not in "iu" or a.ndim > 1 or a.size != count or np.any((a != 0) & (a != 1)):
                raise InvalidArgument(f"action: expected {count} integer(s) in {{0, 1}}, got {_shown(actions)}")
            return np.where(a.reshape(count) == 1, self.force_mag, -self.force_mag)
        if a.dtype.kind not in "fiu" or a.size != count:
            raise InvalidArgument(f"action: expected {count} real number(s), got {_shown(actions)}")
        u = a.astype(np.float64).reshape(count)
        if not np.all(np.isfinite(u)):
            raise InvalidArgument(f"action: must be finite, got {_shown(actions)}")
        return np.clip(u, -self.force_mag, self.force_mag)

    def _sample_states(self, rng, count, options):
        low, high = _reset_bounds(options, -self.reset_noise, self.reset_noise)
        nz = 2 * self.model.nv
        return self._start + rng.uniform(low=low, high=high, size=(count, nz))

    @staticmethod
    def _check_render_mode(render_mode):
        if render_mode not in (None, "rgb_array"):
            raise InvalidArgument(f"render_mode: expected None or 'rgb_array', got {_shown(render_mode)}")

    def _step_rows(self, z, u, terminated, threads):
        _ipend._env_step(self.model, z, u, terminated, self.dt, self.substeps, self.integrator,
                         self.x_threshold, self.theta_threshold, self._q_up, threads)

    def _points(self, z):
        return self.model.positions(z[: self.model.nv])["pivots"]


class CartPendulum(_CartPendulumBase, Env):
    """One cart carrying the model's links (any model file, frame, weights, friction).

    Observation z = (x, θ_1..θ_n, ẋ, θ̇_1..θ̇_n), float64, in the model's frame. Action: 0/1 for
    u = −/+force_mag ("discrete"), or u in [−force_mag, force_mag] ("continuous", clipped); u is
    the cart force, or the cart acceleration for `input: acceleration` models. Each step
    integrates dt (in `substeps` steps of the integrator). Reward: task="balance" 1 per step,
    task="swingup" swingup_reward in [0, 1] (upright · centered · small control · small
    velocity), or reward_fn(z, u) (z (1, 2n+2) after the step, u (1,) the input); terminated when
    |x| > x_threshold or a link is more than theta_threshold from upright (None: no limit),
    or the state is no longer finite; truncated after max_episode_steps (None: never). The task
    sets the defaults of start and theta_threshold: balance from "upright" within 12°, swingup
    from "downward" with no angle limit. Reset:
    the `start` equilibrium ("upright", "downward", "up-down", ...) plus uniform noise in
    ±reset_noise on every state (options "low"/"high" override the bounds).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, model=None, dt=0.02, integrator="rk4", action="discrete", force_mag=10.0,
                 x_threshold=2.4, theta_threshold=TASK_DEFAULT, max_episode_steps=500,
                 start=None, reset_noise=0.05, substeps=1, render_mode=None, task="balance",
                 reward_fn=None):
        self._setup(model, dt, integrator, substeps, action, force_mag, x_threshold,
                    theta_threshold, max_episode_steps, start, reset_noise, task, reward_fn)
        self._check_render_mode(render_mode)
        self.render_mode = render_mode
        self.observation_space = self._single_obs
        self.action_space = self._single_action
        self._z = None
        self._u_discrete = (np.array([-self.force_mag]), np.array([self.force_mag]))
        self._terminated = np.zeros(1, dtype=bool)
        self._elapsed = 0
        self._done = False
        self._diverged_at = None

    @property
    def state(self):
        """The state z (a copy), or None before reset."""
        return None if self._z is None else self._z[0].copy()

    def reset(self, *, seed=None, options=None):
        _check_options(options, ("state", "low", "high"))
        super().reset(seed=seed)
        if options is not None and "state" in options:
            if "low" in options or "high" in options:
                raise InvalidArgument("options: 'state' is an exact start: it takes no 'low' or 'high'")
            self._z = _start_states(options["state"], 1, 2 * self.model.nv, "options['state']")
        else:
            self._z = np.ascontiguousarray(self._sample_states(self.np_random, 1, options))
        self._elapsed = 0
        self._done = False
        self._diverged_at = None
        return self._z[0].copy(), {}

    def step(self, action):
        if self._z is None:
            raise InvalidArgument("step: call reset() before step()")
        if self.action_type == "discrete" and type(action) in (int, np.int64) and (action == 0 or action == 1):
            u = self._u_discrete[int(action)]  # the common case without array checks
        else:
            u = self._inputs(action, 1)
        try:
            self._step_rows(self._z, u, self._terminated, 1)
        except InvalidArgument:
            if not np.all(np.isfinite(self._z)):
                since = "" if self._diverged_at is None else f" since step {self._diverged_at}"
                raise InvalidArgument(
                    f"step: the episode diverged (the state is no longer finite{since}): "
                    "call reset() before stepping again") from None
            raise
        self._elapsed += 1
        if self._diverged_at is None and self._terminated[0] and not np.all(np.isfinite(self._z)):
            self._diverged_at = self._elapsed
        terminated = bool(self._terminated[0])
        reward = 0.0 if self._done else float(self._rewards(self._z, u)[0])
        self._done = self._done or terminated
        truncated = self.max_episode_steps is not None and self._elapsed >= self.max_episode_steps
        return self._z[0].copy(), reward, terminated, bool(truncated), {"u": float(u[0])}

    def render(self):
        if self._z is None or self.render_mode != "rgb_array":
            return None
        reach = float(np.sum(self.model.lengths))
        return render_frame(self._points(self._z[0]), min(self.x_threshold, 10 * reach), reach=reach)


class CartPoleV1(Env):
    """Gymnasium's CartPole-v1, exactly: its equations (Barto, Sutton & Anderson; Gymnasium's
    cartpole.py) in C++ with the same operations in the same order, Euler with τ = 0.02 s, force
    ±10 N, termination at 12° and 2.4 m, reward 1 per step (0 after termination), truncation
    after 500 steps, reset uniform in (−0.05, 0.05) from the seeded np_random. Observation
    (x, ẋ, θ, θ̇) as float32 (the float64 state is `env.state`), θ clockwise from up."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, render_mode=None, sutton_barto_reward=False):
        if sutton_barto_reward:
            raise InvalidArgument("sutton_barto_reward: only False (CartPole-v1's default) is supported")
        self.gravity, self.masscart, self.masspole, self.length = 9.8, 1.0, 0.1, 0.5
        self.force_mag, self.tau, self.kinematics_integrator = 10.0, 0.02, "euler"
        self.theta_threshold_radians = 12 * 2 * math.pi / 360
        self.x_threshold = 2.4
        self.max_episode_steps = 500
        high = np.array([self.x_threshold * 2, np.finfo(np.float32).max,
                         self.theta_threshold_radians * 2, np.finfo(np.float32).max], dtype=np.float32)
        self.action_space = Discrete(2)
        self.observation_space = Box(-high, high, dtype=np.float32)
        _CartPendulumBase._check_render_mode(render_mode)
        self.render_mode = render_mode
        self.state = None
        self.steps_beyond_terminated = None
        self._elapsed = 0

    def step(self, action):
        if not self.action_space.contains(action):
            raise InvalidArgument(f"action: expected 0 or 1, got {_shown(action)}")
        if self.state is None:
            raise InvalidArgument("step: call reset() before step()")
        force = self.force_mag if action == 1 else -self.force_mag
        state, terminated = _ipend._cartpole_step(self.state, force, self.kinematics_integrator == "euler")
        self.state = state
        if not terminated:
            reward = 1.0
        elif self.steps_beyond_terminated is None:
            self.steps_beyond_terminated = 0
            reward = 1.0
        else:
            self.steps_beyond_terminated += 1
            reward = 0.0
        self._elapsed += 1
        truncated = self._elapsed >= self.max_episode_steps
        return np.array(self.state, dtype=np.float32), reward, bool(terminated), truncated, {}

    def reset(self, *, seed=None, options=None):
        _check_options(options, ("low", "high"))
        super().reset(seed=seed)
        low, high = _reset_bounds(options, -0.05, 0.05)
        self.state = self.np_random.uniform(low=low, high=high, size=(4,))
        self.steps_beyond_terminated = None
        self._elapsed = 0
        return np.array(self.state, dtype=np.float32), {}

    def render(self):
        if self.state is None or self.render_mode != "rgb_array":
            return None
        x, _, theta, _ = self.state
        pole = 2 * self.length
        points = [(x, 0.0), (x + pole * math.sin(theta), pole * math.cos(theta))]
        return render_frame(points, self.x_threshold, reach=pole)


# The model-file fields CartPendulumVector may randomize: numbers whose change leaves every flag
# of the model (the code path of the SIMD step) as it is. Links count from 1, as θ_1 does.
RANDOMIZABLE = ("gravity", "coulomb_velocity", "cart.mass", "cart.damping", "cart.coulomb",
                "links.*.mass", "links.*.length", "links.*.com", "links.*.inertia", "links.*.damping",
                "links.*.coulomb", "links.*.weight.mass", "links.*.weight.position")
_LINK_FIELDS = tuple(k[len("links.*."):] for k in RANDOMIZABLE if k.startswith("links.*."))
# Fields that choose the model's structure rather than its numbers.
_STRUCTURAL = ("frame", "frame.reference", "frame.direction", "angles", "friction", "simplified", "input")


def _randomized_fields(model, randomize):
    """The (path, lo, hi) of every field `randomize` names, `*` expanded over the links (in link
    order), in the dict's order; InvalidArgument naming the key or value that is wrong."""
    if not isinstance(randomize, dict) or not randomize:
        raise InvalidArgument(f"randomize: expected a non-empty dict of field path -> (lo, hi), got {_shown(randomize)}")
    links = model.to_dict()["links"]
    has_weight = [isinstance(l.get("weight"), dict) and l["weight"].get("shape", "none") != "none" for l in links]
    can = ", ".join(RANDOMIZABLE)
    out = []
    for key, value in randomize.items():
        if not isinstance(key, str):
            raise InvalidArgument(f"randomize: a key must be a field path (str), got {_shown(key)}")
        name = f"randomize[{key!r}]"
        if key in _STRUCTURAL or key.split(".")[-1] in ("shape", "axis"):
            raise InvalidArgument(f"randomize: {key!r} chooses the model's structure, not a number: it cannot be randomized (copies share it; randomizable: {can})")
        parts = key.split(".", 2)
        if len(parts) == 3 and parts[0] == "links" and parts[2] in _LINK_FIELDS:
            if parts[1] == "*":
                indices = [i for i in range(1, len(links) + 1) if not parts[2].startswith("weight.") or has_weight[i - 1]]
                if not indices:
                    raise InvalidArgument(f"randomize: {key!r}: no link of this model has a weight")
            elif parts[1].isdigit() and 1 <= int(parts[1]) <= len(links) and str(int(parts[1])) == parts[1]:
                indices = [int(parts[1])]
                if parts[2].startswith("weight.") and not has_weight[indices[0] - 1]:
                    raise InvalidArgument(f"randomize: {key!r}: link {indices[0]} has no weight")
            else:
                raise InvalidArgument(f"randomize: {key!r}: no such link (links count 1 ... {len(links)}, or *)")
            paths = [f"links.{i}.{parts[2]}" for i in indices]
        elif key in RANDOMIZABLE and not key.startswith("links."):
            paths = [key]
        else:
            raise InvalidArgument(f"randomize: {key!r} is not a field that can be randomized (randomizable: {can})")
        if not (isinstance(value, (tuple, list, np.ndarray)) and len(value) == 2 and all(_is_real(f) for f in value)):
            raise InvalidArgument(f"{name}: expected a (lo, hi) pair of real factors, got {_shown(value)}")
        lo, hi = float(value[0]), float(value[1])
        if not (math.isfinite(lo) and math.isfinite(hi) and lo > 0 and hi > 0):
            raise InvalidArgument(f"{name}: the factors must be > 0 and finite, got ({_shown(value[0])}, {_shown(value[1])})")
        if lo > hi:
            raise InvalidArgument(f"{name}: need lo <= hi, got ({_shown(value[0])}, {_shown(value[1])})")
        for path in paths:
            if any(path == p for p, _, _ in out):
                raise InvalidArgument(f"randomize: {path!r} is named twice (by {key!r} and an earlier key)")
            out.append((path, lo, hi))
    return out


class CartPendulumVector(_CartPendulumBase, VectorEnv):
    """num_envs copies of CartPendulum (same options), stepped together by one C++ call without
    the GIL on `threads` cores (0: every core). Observations (num_envs, 2(n+1)) float64; actions
    (num_envs,) of 0/1, or (num_envs,) / (num_envs, 1) reals. Auto-reset as Gymnasium's vector
    environments (next-step mode): the step after a sub-environment terminated or was truncated
    resets it (its action is ignored) and returns its new start state with reward 0 and
    terminated = truncated = False. reset(seed=s) seeds one generator for all copies;
    reset(seed=[s_0, ..., s_{num_envs-1}]) gives copy i a generator of its own.

    task and reward_fn as CartPendulum's (reward_fn(z, u) with z (num_envs, 2n+2) after the step
    and u (num_envs,) the inputs; the copies that reset at a step get 0).

    randomize={"links.*.mass": (0.8, 1.2), ...}: each copy's model is the base model with each
    field times a factor drawn uniformly in [lo, hi] at each of its resets (autoresets too);
    info["parameters"] gives every copy's values (docs/PYTHON.md, "Randomized models").

    Thread-safe: reset, step and render called from several threads take turns (a lock), each
    call whole, so the copies see a sequence of whole steps as from one thread."""

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs, model=None, dt=0.02, integrator="rk4", action="discrete",
                 force_mag=10.0, x_threshold=2.4, theta_threshold=TASK_DEFAULT,
                 max_episode_steps=500, start=None, reset_noise=0.05, substeps=1, threads=0,
                 render_mode=None, randomize=None, task="balance", reward_fn=None):
        if not _is_integer(num_envs, 1, 2**63 - 1):
            raise InvalidArgument(f"num_envs: must be an integer >= 1, got {_shown(num_envs)}")
        if not _is_integer(threads, 0, math.inf):
            raise InvalidArgument(f"threads: must be an integer >= 0 (0: every core), got {_shown(threads)}")
        num_envs, threads = int(num_envs), int(threads)
        self._setup(model, dt, integrator, substeps, action, force_mag, x_threshold,
                    theta_threshold, max_episode_steps, start, reset_noise, task, reward_fn)
        self._check_render_mode(render_mode)
        self._fields = [] if randomize is None else _randomized_fields(self.model, randomize)
        self.num_envs = num_envs
        self.threads = threads
        self.render_mode = render_mode
        nz = 2 * self.model.nv
        self.single_observation_space = self._single_obs
        self.single_action_space = self._single_action
        self.observation_space = Box(-np.inf, np.inf, shape=(num_envs, nz), dtype=np.float64)
        if action == "discrete":
            self.action_space = MultiDiscrete(np.full(num_envs, 2))
        else:
            self.action_space = Box(-self.force_mag, self.force_mag, shape=(num_envs, 1), dtype=np.float32)
        self._core = _ipend._VectorEnvCore(
            self.model, num_envs, self.dt, self.substeps, self.integrator, action == "discrete",
            self.force_mag, self.x_threshold, self.theta_threshold, self._q_up,
            0 if self.max_episode_steps is None else self.max_episode_steps, threads)
        if self._fields:
            self._base_values = self._core.randomize([p for p, _, _ in self._fields])
            self._lo = np.array([lo for _, lo, _ in self._fields])
            self._hi = np.array([hi for _, _, hi in self._fields])
        self._rng = np.random.default_rng()
        self._rngs = None  # one generator per copy after reset(seed=[...])
        self._started = False
        # One step reads the copies to reset, draws their start states and steps, the C++ part
        # without the GIL: a second thread in between would see a half-done step.
        self._lock = threading.Lock()

    @property
    def np_random(self):
        return self._rng

    @property
    def _z(self):
        """The copies' states (num_envs, 2n+2), a copy."""
        return self._core.observations()

    @property
    def randomized_fields(self):
        """The field paths randomize names, `*` expanded (the keys of info["parameters"])."""
        return [p for p, _, _ in self._fields]

    def _draw(self, rows, options):
        """Start states (len(rows), 2n+2) and randomized values (len(rows), fields) or None for
        the copies `rows` (in row order): each copy's state, then its factors, from its own
        generator after reset(seed=[...]); else all states, then all factors, from np_random."""
        count, nz, nf = len(rows), 2 * self.model.nv, len(self._fields)
        low, high = _reset_bounds(options, -self.reset_noise, self.reset_noise)
        exact = options is not None and "state" in options
        if self._rngs is None:
            states = None if exact else self._start + self._rng.uniform(low=low, high=high, size=(count, nz))
            factors = self._lo + (self._hi - self._lo) * self._rng.random((count, nf)) if nf else None
        else:
            states = None if exact else np.empty((count, nz))
            factors = np.empty((count, nf)) if nf else None
            for k, i in enumerate(rows):
                rng = self._rngs[i]
                if not exact:
                    states[k] = self._start + rng.uniform(low=low, high=high, size=nz)
                if nf:
                    factors[k] = self._lo + (self._hi - self._lo) * rng.random(nf)
        with np.errstate(over="ignore"):  # an overflowing value is refused by the core
            values = None if factors is None else self._base_values * factors
        return states, values

    def _info(self):
        if not self._fields:
            return {}
        p = self._core.parameters()
        return {"parameters": {path: p[f] for f, (path, _, _) in enumerate(self._fields)}}

    def _seed(self, seed):
        if seed is None:
            return
        if _is_integer(seed, 0, math.inf):
            self._rng, self._rngs = np.random.default_rng(int(seed)), None
            return
        if isinstance(seed, (list, tuple, np.ndarray)) and len(seed) == self.num_envs and all(
                s is None or _is_integer(s, 0, math.inf) for s in seed):
            self._rngs = [np.random.default_rng(None if s is None else int(s)) for s in seed]
            return
        raise InvalidArgument(f"seed: expected None, an integer >= 0 or a list of {self.num_envs} of them (one per copy), got {_shown(seed)}")

    def reset(self, *, seed=None, options=None):
        """Resets every copy (or those of options["reset_mask"]); options: "low"/"high" (the
        noise bounds), "state" (an exact start: (2n+2,) or (num_envs, 2n+2)), "reset_mask"
        ((num_envs,) bools)."""
        _check_options(options, ("state", "reset_mask", "low", "high"))
        nz = 2 * self.model.nv
        with self._lock:
            rows = np.arange(self.num_envs)
            if options is not None and "reset_mask" in options:
                mask = options["reset_mask"]
                if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,)):
                    raise InvalidArgument(f"options['reset_mask']: expected a bool array of shape ({self.num_envs},), got {_shown(mask)}")
                if not self._started and not mask.all():
                    raise InvalidArgument("options['reset_mask']: the first reset resets every copy")
                rows = np.flatnonzero(mask)
            if options is not None and "state" in options:
                if "low" in options or "high" in options:
                    raise InvalidArgument("options: 'state' is an exact start: it takes no 'low' or 'high'")
                exact = _start_states(options["state"], self.num_envs, nz, "options['state']")[rows]
            self._seed(seed)
            states, values = self._draw(rows, options)
            if states is None:
                states = exact
            if values is not None:
                self._core.set_parameters(rows, values)
            if len(rows) == self.num_envs:
                obs = self._core.reset(states)
            else:
                obs = self._core.reset_rows(rows, states)
            self._started = True
            return obs, self._info()

    def step(self, actions):
        """One C++ call steps every copy (the actions mapped to inputs, the physics, the
        termination and truncation flags, the rewards and the autoreset bookkeeping); only the
        start states (and models) of the copies that reset are drawn here."""
        with self._lock:
            if not self._started:
                raise InvalidArgument("step: call reset() before step()")
            fresh = values = None
            if self._core.pending:
                rows = self._core.pending_rows() if self._rngs is not None else range(self._core.pending)
                fresh, values = self._draw(rows, None)
            obs, reward, terminated, truncated = self._core.step(actions, fresh, values)
            if self.task != "balance" or self.reward_fn is not None:
                # The core gives 1 per step and 0 to the copies that reset at this step.
                reward = np.where(reward == 0.0, 0.0,
                                  self._rewards(obs, self._inputs(actions, self.num_envs)))
            return obs, reward, terminated, truncated, self._info()

    def render(self):
        """The first sub-environment, as CartPendulum.render."""
        if not self._started or self.render_mode != "rgb_array":
            return None
        with self._lock:
            z = self._z[0]
        reach = float(np.sum(self.model.lengths))
        return render_frame(self._points(z), min(self.x_threshold, 10 * reach), reach=reach)

    def close(self, **kwargs):
        pass


def _register():
    """Gymnasium ids for the environments (gymnasium.make("ipend/CartPole-v1"), ...), when
    Gymnasium is importable; ids already registered are left alone."""
    if not HAVE_GYMNASIUM:
        return
    registry = getattr(_gym, "registry", {})
    double = {"gravity": 9.81, "frame": {"reference": "top", "direction": "cw"},
              "cart": {"mass": 1.5, "damping": 0.5},
              "links": [{"mass": 0.5, "length": 0.5, "damping": 0.05},
                        {"mass": 0.75, "length": 0.75, "damping": 0.05}]}  # examples/models/double.json
    ids = (
        ("ipend/CartPole-v1", "CartPoleV1", None, {}),
        ("ipend/CartPendulum-v0", "CartPendulum", "CartPendulumVector", {}),
        ("ipend/DoublePendulum-v0", "CartPendulum", "CartPendulumVector", {"model": double}),
        ("ipend/DoublePendulumSwingup-v0", "CartPendulum", "CartPendulumVector",
         {"model": double, "task": "swingup", "x_threshold": 2.4}),
    )
    for env_id, entry, vector_entry, kwargs in ids:
        if env_id in registry:
            continue
        extra = {} if vector_entry is None else {"vector_entry_point": f"ipend.envs:{vector_entry}"}
        try:
            _gym.register(id=env_id, entry_point=f"ipend.envs:{entry}", kwargs=kwargs, **extra)
        except TypeError:  # a Gymnasium without vector entry points (< 1.0)
            _gym.register(id=env_id, entry_point=f"ipend.envs:{entry}", kwargs=kwargs)


_register()
