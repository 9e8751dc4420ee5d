# SPDX-License-Identifier: MIT
"""Speed of the Python package (docs/PERFORMANCE.md, "Python"): the per-call overhead of
Model.forward_dynamics against an empty pybind11 function, env steps per second for one env and
for CartPendulumVector with 4096 double pendulums, against a numpy-vectorized RK4 step of the same
double pendulum written here, and the randomized-model vector env against the fixed-model one, all
in the same run. Wall and CPU time (the machine is shared).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--quick] [--randomized]
"""

import argparse
import os
import time
import timeit

import numpy as np

import ipend
from ipend import _ipend, envs

HERE = os.path.dirname(os.path.abspath(__file__))
DOUBLE = os.path.join(HERE, "..", "examples", "models", "double.json")


def best_per_call(stmt, glb, number, repeat=7):
    """The smallest of `repeat` timings of `number` calls, per call [s]."""
    return min(timeit.repeat(stmt, globals=glb, number=number, repeat=repeat)) / number


class NumpyDoublePendulum:
    """The double pendulum on a cart (examples/models/double.json: top/cw, absolute angles,
    relative joint friction, rods) as numpy arrays over B states: the Lagrangian's M(q) and
    h(q, v) in closed form (docs/DERIVATIVES.md: M_xφj = β_j cos φ_j, M_φjφj = α_j, M_φ1φ2 =
    L_1 β_2 cos(φ_1 − φ_2)), the 3×3 solve by symmetric elimination, and RK4."""

    def __init__(self, d):
        g = d.get("gravity", 9.81)
        m0, d0 = d["cart"]["mass"], d["cart"].get("damping", 0.0)
        (l1, l2) = d["links"]
        m1, L1, m2, L2 = l1["mass"], l1["length"], l2["mass"], l2["length"]
        c1, c2 = L1 / 2, L2 / 2
        Io1, Io2 = m1 * L1 * L1 / 12 + m1 * c1 * c1, m2 * L2 * L2 / 12 + m2 * c2 * c2
        self.m = m0 + m1 + m2
        self.b1, self.b2 = m1 * c1 + L1 * m2, m2 * c2
        self.a1, self.a2 = Io1 + L1 * L1 * m2, Io2
        self.a12 = L1 * self.b2
        self.g, self.d0, self.d1, self.d2 = g, d0, l1.get("damping", 0.0), l2.get("damping", 0.0)

    def qdd(self, z, u):
        p1, p2, xd, w1, w2 = z[:, 1], z[:, 2], z[:, 3], z[:, 4], z[:, 5]
        c1, s1, c2, s2 = np.cos(p1), np.sin(p1), np.cos(p2), np.sin(p2)
        c12, s12 = np.cos(p1 - p2), np.sin(p1 - p2)
        # M = [[m, e, f], [e, a1, k], [f, k, a2]]
        e, f, k = self.b1 * c1, self.b2 * c2, self.a12 * c12
        w1s, w2s = w1 * w1, w2 * w2
        r0 = u - (-self.b1 * s1 * w1s - self.b2 * s2 * w2s + self.d0 * xd)
        r1 = -(self.a12 * s12 * w2s - self.g * self.b1 * s1 + self.d1 * w1 - self.d2 * (w2 - w1))
        r2 = -(-self.a12 * s12 * w1s - self.g * self.b2 * s2 + self.d2 * (w2 - w1))
        # Eliminate x: the 2×2 Schur complement in the angles.
        im = 1.0 / self.m
        A11, A12, A22 = self.a1 - e * e * im, k - e * f * im, self.a2 - f * f * im
        y1, y2 = r1 - e * r0 * im, r2 - f * r0 * im
        det = A11 * A22 - A12 * A12
        t1 = (A22 * y1 - A12 * y2) / det
        t2 = (A11 * y2 - A12 * y1) / det
        x = (r0 - e * t1 - f * t2) * im
        return np.stack([x, t1, t2], axis=1)

    def f(self, z, u):
        return np.concatenate([z[:, 3:], self.qdd(z, u)], axis=1)

    def rk4(self, z, u, h):
        k1 = self.f(z, u)
        k2 = self.f(z + (0.5 * h) * k1, u)
        k3 = self.f(z + (0.5 * h) * k2, u)
        k4 = self.f(z + h * k3, u)
        return z + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def timed(fn, repeat):
    """Best wall time of `repeat` runs and the CPU time (all threads) of that run [s]."""
    best = (float("inf"), 0.0)
    for _ in range(repeat):
        w, c = time.perf_counter(), time.process_time()
        fn()
        w, c = time.perf_counter() - w, time.process_time() - c
        best = min(best, (w, c))
    return best


# The randomization of the randomized vector env (docs/PYTHON.md, "Randomized models").
RANDOMIZE = {"cart.mass": (0.8, 1.2), "cart.damping": (0.5, 1.5), "links.*.mass": (0.8, 1.2),
             "links.*.length": (0.9, 1.1), "links.*.inertia": (0.8, 1.2), "links.*.damping": (0.5, 1.5)}


def randomized_vs_fixed(model, steps, rep):
    """env-steps/s of CartPendulumVector(4096 double pendulums, RK4, dt = 0.01 s) with randomized
    models (RANDOMIZE) against the fixed model, same options, the two timed alternately in one
    run, in two settings: no limits (copies reset only at truncation, all at step 201: the cost of per-lane models in the step and
    of info["parameters"]) and CartPole's limits with truncation at 200 steps (copies end and
    reset, and the randomized ones build a new model at each reset)."""
    N = 4096
    print("\n== randomized models vs the fixed model: 4096 double pendulums, RK4, dt = 0.01 s ==")
    acts = np.random.default_rng(1).integers(0, 2, N)
    for setting, limits in (("truncation only", dict(x_threshold=None, theta_threshold=None)),
                            ("CartPole limits", {})):
        for threads in (1, 0):
            opts = dict(model=model, dt=0.01, max_episode_steps=200, threads=threads, **limits)
            fixed = envs.CartPendulumVector(N, **opts)
            rand = envs.CartPendulumVector(N, randomize=RANDOMIZE, **opts)
            best, resets = {}, {}
            for _ in range(rep):
                for name, vec in (("fixed", fixed), ("randomized", rand)):
                    vec.reset(seed=0)
                    ended = 0
                    w = time.perf_counter()
                    for _ in range(steps):
                        out = vec.step(acts)
                        ended += int(np.count_nonzero(out[2] | out[3]))
                    w = time.perf_counter() - w
                    best[name] = min(best.get(name, float("inf")), w)
                    resets[name] = ended
            label = "every core" if threads == 0 else f"{threads} thread"
            f, r = steps * N / best["fixed"], steps * N / best["randomized"]
            print(f"{setting:15s} {label:10s} fixed {f:12,.0f} env-steps/s, randomized {r:12,.0f}: "
                  f"{100 * r / f:5.1f} % ({resets['randomized'] / steps:.0f} resets per step)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--randomized", action="store_true", help="only the randomized-vs-fixed vector env")
    args = ap.parse_args()
    n_calls = 20000 if args.quick else 200000
    rep = 3 if args.quick else 7
    print(f"load average before: {os.getloadavg()}")
    if args.randomized:
        randomized_vs_fixed(ipend.Model.from_file(DOUBLE), 50 if args.quick else 300, rep)
        print(f"\nload average after: {os.getloadavg()}")
        return

    model = ipend.Model.from_file(DOUBLE)
    q, v = np.array([0.0, 0.1, -0.05]), np.zeros(3)
    glb = dict(fd=model.forward_dynamics, e0=_ipend._empty, e3=_ipend._empty3, q=q, v=v)
    t_e0 = best_per_call("e0()", glb, n_calls, rep)
    t_e3 = best_per_call("e3(q, v, 1.0)", glb, n_calls, rep)
    t_fd = best_per_call("fd(q, v, 1.0)", glb, n_calls, rep)
    B = 100000
    Q, V, U = np.tile(q, (B, 1)), np.tile(v, (B, 1)), np.ones(B)
    t_row = timed(lambda: model.forward_dynamics_batch(Q, V, U, threads=1), rep)[0] / B
    print("\n== one forward_dynamics call from Python (double pendulum) ==")
    print(f"empty pybind11 function, no arguments   {t_e0 * 1e6:8.3f} us")
    print(f"empty pybind11 function, 3 arguments    {t_e3 * 1e6:8.3f} us")
    print(f"model.forward_dynamics(q, v, u)         {t_fd * 1e6:8.3f} us")
    print(f"  C++ work per state (batch, 1 thread)  {t_row * 1e6:8.3f} us")
    print(f"  overhead = call - C++ work            {(t_fd - t_row) * 1e6:8.3f} us (target <= 1.5)")
    print(f"  call - empty call (no arguments)      {(t_fd - t_e0) * 1e6:8.3f} us")

    print("\n== one environment, steps per second ==")
    for name, env, action in (("CartPendulum(double.json), RK4", envs.CartPendulum(model=model, dt=0.01, x_threshold=None, theta_threshold=None, max_episode_steps=None), 1),
                              ("CartPoleV1", envs.CartPoleV1(), 1)):
        env.reset(seed=0)
        steps = 5000 if args.quick else 50000

        def run():
            for _ in range(steps):
                if env.step(action)[2]:
                    env.reset()

        w, c = timed(run, 3)
        print(f"{name:34s} {steps / w:12,.0f} steps/s (wall), {steps / c:12,.0f} per CPU-s")

    print("\n== 4096 double pendulums, one RK4 step (dt = 0.01 s) per env step ==")
    N = 4096
    d = model.to_dict()
    ref = NumpyDoublePendulum(d)
    rng = np.random.default_rng(0)
    z0 = np.concatenate([rng.uniform(-0.05, 0.05, (N, 3)), rng.uniform(-0.05, 0.05, (N, 3))], axis=1)
    u = rng.choice([-10.0, 10.0], N)
    mine = model.step_batch(z0, u, 0.01, threads=1)
    theirs = ref.rk4(z0, u, 0.01)
    print(f"numpy step vs ipend step_batch: max |difference| {np.max(np.abs(mine - theirs)):.2e}")
    steps = 20 if args.quick else 100
    z = z0.copy()

    def numpy_run():
        nonlocal z
        for _ in range(steps):
            z = ref.rk4(z, u, 0.01)

    w_np, c_np = timed(numpy_run, rep)
    rate_np = steps * N / w_np
    print(f"numpy-vectorized RK4                {rate_np:14,.0f} env-steps/s (CPU {steps * N / c_np:,.0f}/CPU-s)")
    results = {}
    for threads in (1, 0):
        vec = envs.CartPendulumVector(N, model=model, dt=0.01, x_threshold=None, theta_threshold=None,
                                      max_episode_steps=None, threads=threads)
        vec.reset(seed=0)
        acts = rng.integers(0, 2, N)

        def vec_run():
            for _ in range(steps):
                vec.step(acts)

        w, c = timed(vec_run, rep)
        results[threads] = steps * N / w
        label = "every core" if threads == 0 else f"{threads} thread"
        print(f"CartPendulumVector, {label:11s}     {steps * N / w:14,.0f} env-steps/s "
              f"(CPU {steps * N / c:,.0f}/CPU-s), {results[threads] / rate_np:5.1f}x numpy")
        # Against our own forward dynamics in this run (an RK4 step evaluates it four times).
        print(f"  CPU per env step = {c / (steps * N) / t_row:4.2f} x forward_dynamics per state "
              f"({t_row * 1e9:.0f} ns, batch, 1 thread)")
    kb = model.step_batch

    def batch_run():
        for _ in range(steps):  # each result dropped, as the env's: memory is reused, not new
            kb(z0, u, 0.01, threads=0)

    w, c = timed(batch_run, rep)
    print(f"model.step_batch, every core         {steps * N / w:14,.0f} steps/s, {steps * N / w / rate_np:5.1f}x numpy")
    randomized_vs_fixed(model, 50 if args.quick else 300, rep)
    print(f"\nload average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
