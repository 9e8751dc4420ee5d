# SPDX-License-Identifier: MIT
"""Sweeps of closed-loop runs: regions of attraction over grids of initial states, Monte Carlo
robustness over model parameters, or both (docs/SWEEPS.md).

Every point is one closed loop of the C++ kernel (control/closed_loops.hpp): the controller
samples the state every dt of its plan and holds u = clamp(u* - K (z - z*), +-u_max); RK4 steps
of at most `step` integrate the motion to t_end. A point succeeds when the run stayed finite and
within the rail and |z(t_end) - z*| <= tol entrywise (angles wrapped).

Points are cut into tasks; the in-process default runs them on threads (the kernel releases the
GIL), a Dask LocalCluster or an existing Dask scheduler runs them on worker processes. A point's
result depends on the point alone (its parameters are drawn from (seed, sample index)), so the
table is bit-identical whatever the execution mode, the number of workers, the cut into tasks
or the order tasks finish.

>>> import ipend, ipend.sweep as sw
>>> model = ipend.Model.from_file("examples/models/single.json")
>>> s = sw.Sweep(model, sw.lqr_controller(model), grid=["theta1=-0.6:0.6:25"], t_end=5)
>>> table = s.run()            # dict of numpy columns: theta1, success, peak_u, ...
"""

import argparse
import concurrent.futures as _futures
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import _ipend
from ._ipend import InvalidArgument

__all__ = ["Sweep", "lqr_controller", "plan_controller", "open_loop", "read_plan", "wilson_interval",
           "write_csv", "main"]

RESULT_COLUMNS = ("success", "peak_u", "peak_x", "final_error")


def _state_names(links):
    return (["x"] + [f"theta{i}" for i in range(1, links + 1)] + ["x_dot"]
            + [f"theta{i}_dot" for i in range(1, links + 1)])


def _number(text, what):
    try:
        x = float(text)
    except ValueError:
        raise InvalidArgument(f"{what}: '{text}' is not a number") from None
    if not math.isfinite(x):
        raise InvalidArgument(f"{what}: must be finite, got {text}")
    return x


def _equilibrium_state(model, at):
    """z* = (q*, 0) of the equilibrium named `at` (upright, downward, up-down, ...)."""
    if not isinstance(at, str):
        raise InvalidArgument(f"at: expected an equilibrium name, got {at!r}")
    q = model.equilibrium(at)["q"]
    return np.concatenate([q, np.zeros(model.nv)])


def lqr_controller(model, at="upright", q_diag=None, r=1.0, sample_time=0.01, u_max=math.inf):
    """The discrete LQR about the equilibrium `at` for a zero-order hold at `sample_time` [s], as
    `ipend simulate --lqr` designs it: the linearization at (q*, 0), c2d, dlqr with Q =
    diag(q_diag) (default all 1) and R = r. Returns the controller dict of a one-row plan
    (t0, dt, u_max, z, u, K) plus its target z* and the nominal start z* (the grid's centre)."""
    nz = 2 * model.nv
    target = _equilibrium_state(model, at)
    w = np.ones(nz) if q_diag is None else np.asarray(q_diag, dtype=float)
    if w.shape != (nz,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidArgument(f"q_diag: expected {nz} numbers >= 0 (x, angles, rates), got {q_diag!r}")
    if not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
        raise InvalidArgument(f"r: must be > 0 and finite, got {r!r}")
    if not (isinstance(sample_time, (int, float)) and math.isfinite(sample_time) and sample_time > 0):
        raise InvalidArgument(f"sample_time: must be > 0 and finite, got {sample_time!r}")
    if not (isinstance(u_max, (int, float)) and u_max > 0):
        raise InvalidArgument(f"u_max: must be > 0 (inf: no bound), got {u_max!r}")
    lin = model.linearize(target[:model.nv])
    Ad, Bd = _ipend.c2d(lin["A"], lin["B"], float(sample_time))
    K = _ipend.dlqr(Ad, Bd, np.diag(w), np.array([[float(r)]]))["K"]
    return {"t0": 0.0, "dt": float(sample_time), "u_max": float(u_max), "z": target[None, :].copy(),
            "u": np.zeros(1), "K": np.asarray(K, dtype=float).reshape(1, nz), "target": target,
            "start": target.copy()}


def read_plan(path, model, u_max):
    """The plan file `ipend swingup` writes (io/plan_csv.hpp) for `model`, with the input bound
    u_max [N or m/s^2]: a dict t0, dt, u_max, maneuver_rows, z (rows, 2n+2), u (rows,), K (rows,
    2n+2). The file's errors name it and the line: "plan.csv:3: k2: ..."."""
    p = os.fspath(path)
    try:
        with open(p, "rb") as f:
            text = f.read().decode("utf-8")
    except OSError as e:
        raise InvalidArgument(f"{p}: cannot open: {e.strerror}") from None
    except UnicodeDecodeError:
        raise InvalidArgument(f"{p}: not UTF-8 text") from None
    return _ipend._read_plan(text, model.links, float(u_max), p)


def plan_controller(model, path, u_max):
    """A swing-up plan file replayed as `ipend simulate --controller`: rows dt apart from t0, then
    the last row (the hold at the target). Its target is the last row's state; a grid's offsets
    are taken from the plan's first state."""
    plan = read_plan(path, model, u_max)
    plan["target"] = plan["z"][-1].copy()
    plan["start"] = plan["z"][0].copy()
    return plan


def open_loop(model, at="upright", step=1e-3):
    """No controller: u = 0 (a plan of one row with K = 0, sampled every step). The target and
    the grid's centre are the equilibrium `at`."""
    nz = 2 * model.nv
    target = _equilibrium_state(model, at)
    return {"t0": 0.0, "dt": float(step), "u_max": math.inf, "z": target[None, :].copy(),
            "u": np.zeros(1), "K": np.zeros((1, nz)), "target": target, "start": target.copy()}


def _parse_grid(spec, links):
    """'NAME=lo:hi:count' -> (name, state index, values)."""
    name, sep, rest = spec.partition("=")
    names = _state_names(links)
    if not sep:
        raise InvalidArgument(f"grid: expected NAME=lo:hi:count, got '{spec}'")
    if name not in names:
        raise InvalidArgument(f"grid: '{name}' is not a state of this model "
                              f"(x, theta1..theta{links}, x_dot, theta1_dot..theta{links}_dot)")
    parts = rest.split(":")
    if len(parts) != 3:
        raise InvalidArgument(f"grid: {name}: expected lo:hi:count, got '{rest}'")
    lo, hi = _number(parts[0], f"grid: {name}: lo"), _number(parts[1], f"grid: {name}: hi")
    try:
        count = int(parts[2])
    except ValueError:
        raise InvalidArgument(f"grid: {name}: count must be an integer >= 1, got '{parts[2]}'") from None
    if count < 1:
        raise InvalidArgument(f"grid: {name}: count must be an integer >= 1, got {count}")
    if lo > hi:
        raise InvalidArgument(f"grid: {name}: lo must be <= hi, got {parts[0]} > {parts[1]}")
    if count == 1 and lo != hi:
        raise InvalidArgument(f"grid: {name}: one point needs lo = hi, got {parts[0]}:{parts[1]}")
    return name, names.index(name), np.linspace(lo, hi, count)


def _field_paths(d, pattern):
    """The numeric leaves of the model dict d that `pattern` names ('cart.mass',
    'links.2.length', 'links.*.mass': links count from 1), in link order."""
    parts = pattern.split(".")
    links = d.get("links", [])
    if parts[0] == "links" and len(parts) >= 3:
        if parts[1] == "*":
            indices = range(1, len(links) + 1)
        else:
            try:
                indices = [int(parts[1])]
            except ValueError:
                raise InvalidArgument(f"vary: '{pattern}': a link is a number from 1 or *") from None
            if not 1 <= indices[0] <= len(links):
                raise InvalidArgument(f"vary: '{pattern}': the model has links 1..{len(links)}")
        paths = [".".join(["links", str(i)] + parts[2:]) for i in indices]
    else:
        paths = [pattern]
    for p in paths:
        value = _get(d, p)
        if value is None:
            raise InvalidArgument(
                f"vary: '{p}' is not a number the model file sets (docs/MODEL_FILES.md; a com or "
                f"inertia left to its thin-rod default follows mass and length: set it in the file "
                f"to vary it)")
    return paths


def _get(d, path):
    node = d
    for i, part in enumerate(path.split(".")):
        if isinstance(node, list):
            k = int(part) - 1 if part.isdigit() else -1
            if not 0 <= k < len(node):
                return None
            node = node[k]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return None
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return None
    return float(node)


def _set(d, path, value):
    parts = path.split(".")
    node = d
    for part in parts[:-1]:
        node = node[int(part) - 1] if isinstance(node, list) else node[part]
    node[parts[-1]] = value


def _parse_vary(spec, d):
    """'FIELD=uniform:lo:hi' or 'FIELD=normal:mean:sd' -> [(path, kind, a, b), ...]."""
    field, sep, rest = spec.partition("=")
    if not sep:
        raise InvalidArgument(f"vary: expected FIELD=uniform:lo:hi or FIELD=normal:mean:sd, got '{spec}'")
    parts = rest.split(":")
    if len(parts) != 3 or parts[0] not in ("uniform", "normal"):
        raise InvalidArgument(f"vary: {field}: expected uniform:lo:hi or normal:mean:sd, got '{rest}'")
    kind = parts[0]
    a, b = _number(parts[1], f"vary: {field}: {parts[0]}"), _number(parts[2], f"vary: {field}: {parts[0]}")
    if kind == "uniform" and not 0 < a <= b:
        raise InvalidArgument(f"vary: {field}: uniform factors need 0 < lo <= hi, got {parts[1]}:{parts[2]}")
    if kind == "normal" and not (a > 0 and b >= 0):
        raise InvalidArgument(f"vary: {field}: normal factors need mean > 0 and sd >= 0, got {parts[1]}:{parts[2]}")
    return [(p, kind, a, b) for p in _field_paths(d, field)]


def _factors(vary, seed, sample):
    """The relative factors of sample `sample`: one draw per field in order, from a generator
    seeded by (seed, sample) alone."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, sample])))
    return [rng.uniform(a, b) if kind == "uniform" else rng.normal(a, b) for _, kind, a, b in vary]


def _sample_model(base, vary, factors, sample):
    d = json.loads(json.dumps(base))
    for (path, _, _, _), f in zip(vary, factors):
        _set(d, path, _get(base, path) * f)
    try:
        return _ipend.Model._from_json(json.dumps(d, allow_nan=False))
    except InvalidArgument as e:
        raise InvalidArgument(f"vary: sample {sample}: the drawn model is not physical: {e}") from None


def _run_task(task):
    """One task: the points [begin, end) of the sweep `task` describes, as arrays of the result
    columns. Module-level and pure (a function of its argument alone), so that Dask can run it on
    any worker and run it again when one is lost."""
    (model_json, base, plan, target, start, offsets, grid_index, samples, vary, seed,
     criteria, begin, end) = task
    points = offsets.shape[0]
    out = {c: np.empty(end - begin, dtype=bool if c == "success" else float) for c in RESULT_COLUMNS}
    p = begin
    while p < end:
        s = p // points  # the sample of point p (one sample when nothing varies)
        last = min(end, (s + 1) * points)
        if vary:
            model = _sample_model(base, vary, _factors(vary, seed, samples[s]), samples[s])
        else:
            model = _ipend.Model._from_json(model_json)
        rows = offsets[p - s * points:last - s * points]
        z0 = np.tile(start, (rows.shape[0], 1))
        z0[:, grid_index] += rows
        r = _ipend._closed_loops(model, z0, plan["t0"], plan["dt"], plan["u_max"], plan["z"], plan["u"],
                                 plan["K"], target, *criteria)
        for c in RESULT_COLUMNS:
            out[c][p - begin:last - begin] = r[c]
        p = last
    return begin, out


class Sweep:
    """A sweep of closed loops of `model` under `controller` (lqr_controller, plan_controller or
    open_loop): grid=["theta1=-0.5:0.5:21", ...] offsets from the controller's start (the target
    for an LQR or open loop, the plan's first state), the last axis varying fastest; vary=
    ["links.*.mass=uniform:0.9:1.1", "cart.mass=normal:1:0.05", ...] relative factors of
    model-file fields, one draw per field and sample (`*` expands over links, each drawn on its
    own) for samples = 0 .. samples-1, seeded by (seed, sample). Points: every sample (outer)
    times every grid point (inner). Criteria: t_end [s] (default the plan's end for a plan, else
    10), tol, rail [m] (inf: none), step (largest RK4 step [s])."""

    def __init__(self, model, controller, grid=(), vary=(), samples=None, seed=1, t_end=None,
                 tol=0.01, rail=math.inf, step=1e-3):
        self.model = model
        self.controller = controller
        self.links = model.links
        self._base = json.loads(model._to_json())
        for name, specs in (("grid", grid), ("vary", vary)):
            if isinstance(specs, str) or not all(isinstance(x, str) for x in specs):
                raise InvalidArgument(f"{name}: expected a list of strings like "
                                      f"{'theta1=-0.5:0.5:21' if name == 'grid' else 'cart.mass=uniform:0.9:1.1'}, "
                                      f"got {specs!r}")
        axes = [_parse_grid(g, self.links) for g in grid]
        names = [a[0] for a in axes]
        for n in names:
            if names.count(n) > 1:
                raise InvalidArgument(f"grid: '{n}' is given twice")
        self.grid_names = names
        self.vary = [v for spec in vary for v in _parse_vary(spec, self._base)]
        paths = [v[0] for v in self.vary]
        for p in paths:
            if paths.count(p) > 1:
                raise InvalidArgument(f"vary: '{p}' is named twice")
        if samples is None:
            samples = 100 if self.vary else 1
        if not (isinstance(samples, (int, np.integer)) and samples >= 1):
            raise InvalidArgument(f"samples: must be an integer >= 1, got {samples!r}")
        if samples > 1 and not self.vary:
            raise InvalidArgument("samples: draws only what --vary names: give a --vary field")
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise InvalidArgument(f"seed: must be an integer >= 0, got {seed!r}")
        self.samples, self.seed = int(samples), int(seed)
        if axes:
            mesh = np.meshgrid(*[a[2] for a in axes], indexing="ij")
            self.offsets = np.stack([m.ravel() for m in mesh], axis=1)
        else:
            self.offsets = np.zeros((1, 0))
        self.grid_index = np.array([a[1] for a in axes], dtype=int)
        rows = controller["z"].shape[0]
        if t_end is None:
            t_end = controller["t0"] + rows * controller["dt"] if rows > 1 else 10.0
        self.t_end = float(t_end)
        self.criteria = (self.t_end, float(step), float(tol), float(rail))
        # The kernel checks the criteria and the plan: ask it once here, on one point.
        self._check()

    @property
    def points(self):
        return self.samples * self.offsets.shape[0]

    def _check(self):
        c = self.controller
        _ipend._closed_loops(self.model, np.zeros((0, 2 * self.model.nv)), c["t0"], c["dt"], c["u_max"], c["z"],
                             c["u"], c["K"], c["target"], *self.criteria)

    def columns(self):
        """The point columns: sample (when anything varies), the grid offsets, the factors."""
        cols = {}
        g = self.offsets.shape[0]
        s = np.repeat(np.arange(self.samples), g)
        if self.vary:
            cols["sample"] = s
        for k, name in enumerate(self.grid_names):
            cols[name] = np.tile(self.offsets[:, k], self.samples)
        if self.vary:
            f = np.array([_factors(self.vary, self.seed, i) for i in range(self.samples)])
            for k, (path, _, _, _) in enumerate(self.vary):
                cols[path + "_factor"] = np.repeat(f[:, k], g)
        return cols

    def tasks(self, points_per_task):
        """The task arguments of _run_task, points_per_task points each (the last ones fewer)."""
        c = self.controller
        plan = {k: c[k] for k in ("t0", "dt", "u_max", "z", "u", "K")}
        model_json = self.model._to_json()
        samples = list(range(self.samples))
        return [(model_json, self._base, plan, c["target"], c["start"], self.offsets, self.grid_index,
                 samples, self.vary, self.seed, self.criteria, b, min(self.points, b + points_per_task))
                for b in range(0, self.points, points_per_task)]

    def points_per_task(self, workers, target_seconds=0.1):
        """Points per task for tasks of ~target_seconds (at least 50 ms of work where the sweep
        has it): one point's time measured here, in-process. How the points are cut changes no
        result, only the overhead and the balance between workers."""
        probe = self.tasks(1)[0]
        t = time.perf_counter()
        _run_task(probe)
        per_point = max(time.perf_counter() - t, 1e-6)
        n = max(1, math.ceil(target_seconds / per_point))
        balanced = math.ceil(self.points / (4 * max(1, workers)))
        return max(1, min(n, max(balanced, math.ceil(0.05 / per_point))))

    def run(self, threads=0, local_cluster=None, scheduler=None, points_per_task=None, progress=None,
            timeout=10.0, client=None):
        """Runs every point and returns the table: the point columns, then success, peak_u, peak_x,
        final_error. Execution: in-process on `threads` threads (0: every core) by default;
        local_cluster=N: a dask.distributed.LocalCluster of N worker processes; scheduler=
        "tcp://host:8786": an existing Dask cluster (given up after `timeout` seconds without an
        answer); client=: an existing dask.distributed.Client (left open). progress(done, total)
        is called as tasks finish."""
        if sum(x is not None for x in (local_cluster, scheduler, client)) > 1:
            raise InvalidArgument("local_cluster, scheduler and client exclude each other: give one")
        workers = threads or os.cpu_count() or 1
        if local_cluster is not None:
            if not (isinstance(local_cluster, (int, np.integer)) and local_cluster >= 1):
                raise InvalidArgument(f"local_cluster: must be an integer >= 1, got {local_cluster!r}")
            workers = int(local_cluster)
        if client is not None:
            workers = max(1, len(client.scheduler_info()["workers"]))
        per = points_per_task or self.points_per_task(workers if scheduler is None else 8)
        tasks = self.tasks(int(per))
        results = [None] * len(tasks)

        def done(k, r):
            results[k] = r
            if progress:
                progress(sum(x is not None for x in results), len(tasks))

        if client is not None:
            _map_dask(client, tasks, done)
        elif local_cluster is None and scheduler is None:
            with _futures.ThreadPoolExecutor(max_workers=workers) as pool:
                futures = {pool.submit(_run_task, t): k for k, t in enumerate(tasks)}
                for f in _futures.as_completed(futures):
                    done(futures[f], f.result())
        else:
            _run_dask(tasks, done, local_cluster, scheduler, timeout)
        table = self.columns()
        for c in RESULT_COLUMNS:
            table[c] = np.concatenate([r[1][c] for r in results])
        return table


def _run_dask(tasks, done, local_cluster, scheduler, timeout):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InvalidArgument("local_cluster/scheduler need Dask: install python3-distributed "
                              "(or pip install distributed)") from None
    cluster = None
    try:
        if local_cluster is not None:
            cluster = LocalCluster(n_workers=int(local_cluster), threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError) as e:
                raise InvalidArgument(f"scheduler: no Dask scheduler answers at '{scheduler}' within "
                                      f"{timeout:g} s ({type(e).__name__})") from None
        try:
            _map_dask(client, tasks, done)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


def _map_dask(client, tasks, done):
    """Submits every task to the client's cluster and hands each result to done(k, result) as it
    comes back. Keys of their own per run: Dask would otherwise reuse results of equal keys."""
    from dask.distributed import as_completed
    stamp = f"{os.getpid()}-{time.time_ns()}"
    futures = client.map(_run_task, tasks, key=[f"ipend-sweep-{stamp}-{k}" for k in range(len(tasks))])
    index = {f.key: k for k, f in enumerate(futures)}
    for f in as_completed(futures):
        done(index[f.key], f.result())


def wilson_interval(successes, n, z=1.959963984540054):
    """The Wilson score interval of a binomial proportion (95 % for the default z)."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def _cell(x):
    if isinstance(x, (bool, np.bool_)):
        return "1" if x else "0"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def csv_text(table):
    """The table as CSV: a header row, then one row per point; reals as the shortest decimal that
    reads back (inf for a run that diverged), success as 0/1."""
    names = list(table)
    cols = [table[n] for n in names]
    lines = [",".join(names)]
    for i in range(len(cols[0])):
        lines.append(",".join(_cell(c[i]) for c in cols))
    return "\n".join(lines) + "\n"


def _write_atomically(path, data):
    """Writes data (bytes) to path through a temporary file in the same folder, renamed over it:
    no partial file is left on an error. A device or FIFO (/dev/null, /dev/stdout, a pipe) is
    written into instead: a file renamed over it would replace the device itself (as root)."""
    try:
        special = os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path)
        if special:
            with open(path, "wb") as f:
                f.write(data)
            return
    except OSError as e:
        raise InvalidArgument(f"{path}: cannot write: {e.strerror}") from None
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ipend-sweep-", dir=folder)
    except OSError as e:
        raise InvalidArgument(f"{path}: cannot write: {e.strerror}") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp's 0600 would hide the file from its group
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise InvalidArgument(f"{path}: cannot write: {e.strerror}") from None


def write_csv(table, path):
    """Writes csv_text(table) to path (atomically)."""
    _write_atomically(path, csv_text(table).encode())


def _gnuplot_string(s):
    return "'" + s.replace("'", "''") + "'"


def plot_script(table, names, title):
    """The gnuplot script of a 2-D grid's map: success (left) and log10 of the final error
    (right) over the two grid offsets, the data inline; the PNG on gnuplot's standard output."""
    a, b = names
    rows = [f"{table[a][i]!r} {table[b][i]!r} {int(table['success'][i])} "
            f"{math.log10(max(table['final_error'][i], 1e-8)) if math.isfinite(table['final_error'][i]) else 'NaN'}"
            for i in range(len(table[a]))]
    g = ["if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {",
         "  set terminal pngcairo size 1100,480 font 'sans,10' noenhanced",
         "} else {", "  set terminal png size 1100,480 noenhanced", "}",
         "set datafile missing 'NaN'", "$map << EOD"] + rows + ["EOD",
         f"set multiplot layout 1,2 title {_gnuplot_string(title)}",
         f"set xlabel {_gnuplot_string('offset of ' + a)}", f"set ylabel {_gnuplot_string('offset of ' + b)}",
         "set view map", "unset key",
         "set autoscale fix", "set palette defined (0 '#d7301f', 1 '#2c7fb8') maxcolors 2", "set cbrange [0:1]",
         "set cbtics ('fails' 0.25, 'succeeds' 0.75)",
         "set title 'success'", "plot $map using 1:2:3 with image",
         "set palette rgbformulae 33,13,10 maxcolors 0", "set autoscale cb", "set cbtics auto",
         "set title 'log10 of the final error (floor 1e-8; blank: diverged)'", "plot $map using 1:2:4 with image",
         "unset multiplot"]
    return "\n".join(g) + "\n"


def write_plot(table, names, path, title):
    """Renders plot_script with gnuplot (the image comes back on its standard output, so no file
    name reaches gnuplot) and writes it to path atomically."""
    try:
        r = subprocess.run(["gnuplot"], input=plot_script(table, names, title).encode(), capture_output=True,
                           timeout=120)
    except FileNotFoundError:
        raise InvalidArgument("plot: gnuplot is not installed (Debian: gnuplot-nox)") from None
    if r.returncode != 0 or not r.stdout.startswith(b"\x89PNG"):
        msg = r.stderr.decode(errors="replace").strip().splitlines()
        raise InvalidArgument("plot: gnuplot failed" + (f": {msg[-1]}" if msg else ""))
    _write_atomically(path, r.stdout)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse would print the usage first)
        sys.stderr.write(f"ipend.sweep: {message}\n")
        sys.exit(2)


def _parser():
    p = _Parser(prog="python3 -m ipend.sweep", description=(
        "Closed-loop sweeps of a model file: a grid of initial-state offsets (region of attraction) "
        "and/or a Monte Carlo over model parameters (robustness), in-process, on a Dask LocalCluster "
        "or on a Dask scheduler. Writes one CSV row per point (docs/SWEEPS.md)."))
    p.add_argument("model", help="model file (JSON, docs/MODEL_FILES.md)")
    p.add_argument("--lqr", action="store_true", help="discrete LQR about --at for a zero-order hold at --sample-time")
    p.add_argument("--controller", metavar="PLAN", help="replay a plan CSV of `ipend swingup` (needs --u-max)")
    p.add_argument("--at", default="upright", help="--lqr's target, open loop's centre (default upright)")
    p.add_argument("--q-diag", help="--lqr: state weights, 2n + 2 numbers >= 0 (default all 1)")
    p.add_argument("--r", type=float, default=None, help="--lqr: input weight > 0 (default 1)")
    p.add_argument("--sample-time", type=float, default=None, help="--lqr: controller sample time [s] (default 0.01)")
    p.add_argument("--u-max", type=float, default=None, help="input bound (required with --controller)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=lo:hi:count",
                   help="initial-state offsets from the controller's start, repeatable (x, theta1..N, x_dot, thetaK_dot)")
    p.add_argument("--vary", action="append", default=[], metavar="FIELD=DIST",
                   help="relative factor of a model-file field: uniform:lo:hi or normal:mean:sd; links.*.FIELD for every link")
    p.add_argument("--samples", type=int, default=None, help="Monte Carlo samples (default 100 with --vary)")
    p.add_argument("--seed", type=int, default=1, help="seed of the parameter draws (default 1)")
    p.add_argument("--t-end", type=float, default=None, help="end of every run [s] (default the plan's end, else 10)")
    p.add_argument("--tol", type=float, default=0.01, help="success: every |z - z*| <= tol at --t-end (default 0.01)")
    p.add_argument("--rail", type=float, default=None, help="a run fails once |x| exceeds this [m]")
    p.add_argument("--h", type=float, default=1e-3, help="largest RK4 step [s] (default 1e-3)")
    p.add_argument("-o", "--output", help="CSV file (default standard output)")
    p.add_argument("--plot", metavar="PNG", help="success map and final error of a 2-D grid (gnuplot)")
    p.add_argument("--threads", type=int, default=0, help="in-process threads (default 0: every core)")
    p.add_argument("--local-cluster", type=int, metavar="N", help="run on a Dask LocalCluster of N worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster (tcp://host:8786)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for --scheduler (default 10)")
    p.add_argument("--task-points", type=int, default=None, help="points per task (default: tasks of ~0.1 s)")
    p.add_argument("--progress", action="store_true", help="a line per finished task on stderr")
    p.add_argument("--report", action="store_true", help="the success rate and its 95 %% Wilson interval on stderr")
    return p


def main(argv=None):
    """python3 -m ipend.sweep: errors are one line on stderr and exit code 2."""
    args = _parser().parse_args(argv)
    # The module proper (not __main__ under -m), so that Dask workers import _run_task by name.
    from ipend import sweep as this
    import ipend
    try:
        return this._main(args, ipend)
    except InvalidArgument as e:
        sys.stderr.write(f"ipend.sweep: {e}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("ipend.sweep: interrupted\n")
        return 130


def _main(args, ipend):
    if args.lqr and args.controller:
        raise InvalidArgument("--lqr and --controller exclude each other: give one (or neither: open loop)")
    lqr_only = [o for o, v in (("--q-diag", args.q_diag), ("--r", args.r), ("--sample-time", args.sample_time))
                if v is not None]
    if lqr_only and not args.lqr:
        raise InvalidArgument(f"{lqr_only[0]} sets up the LQR: give it with --lqr")
    if args.controller and args.u_max is None:
        raise InvalidArgument("--controller: give the plan's input bound with --u-max")
    if args.u_max is not None and not (args.lqr or args.controller):
        raise InvalidArgument("--u-max bounds a controller's input: give it with --controller or --lqr")
    if args.local_cluster is not None and args.scheduler is not None:
        raise InvalidArgument("--local-cluster and --scheduler exclude each other: give one")
    if args.task_points is not None and args.task_points < 1:
        raise InvalidArgument(f"--task-points: must be >= 1, got {args.task_points}")
    if args.threads < 0:
        raise InvalidArgument(f"--threads: must be >= 0 (0: every core), got {args.threads}")
    if not (args.timeout > 0 and math.isfinite(args.timeout)):
        raise InvalidArgument(f"--timeout: must be > 0 and finite, got {args.timeout:g}")
    for name, v in (("--u-max", args.u_max), ("--rail", args.rail), ("--h", args.h), ("--t-end", args.t_end),
                    ("--sample-time", args.sample_time)):
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise InvalidArgument(f"{name}: must be > 0 and finite, got {v:g}")
    if not (args.tol >= 0 and math.isfinite(args.tol)):
        raise InvalidArgument(f"--tol: must be >= 0 and finite, got {args.tol:g}")
    model = ipend.Model.from_file(args.model)
    if args.lqr:
        q_diag = None
        if args.q_diag is not None:
            q_diag = [_number(x.strip(), "--q-diag") for x in args.q_diag.split(",")]
        controller = lqr_controller(model, args.at, q_diag, 1.0 if args.r is None else args.r,
                                    0.01 if args.sample_time is None else args.sample_time,
                                    math.inf if args.u_max is None else args.u_max)
    elif args.controller:
        controller = plan_controller(model, args.controller, args.u_max)
    else:
        controller = open_loop(model, args.at, args.h)
    if args.plot and (len(args.grid) != 2 or args.vary):
        raise InvalidArgument("--plot: maps a 2-D grid: give exactly two --grid axes and no --vary")
    for path in (args.output, args.plot):
        if path is not None:
            folder = os.path.dirname(os.path.abspath(path))
            special = os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path)
            if os.path.isdir(path) or not os.access(path if special else folder, os.W_OK):
                raise InvalidArgument(f"{path}: cannot write: not a writable file path")
    s = Sweep(model, controller, grid=args.grid, vary=args.vary, samples=args.samples, seed=args.seed,
              t_end=args.t_end, tol=args.tol, rail=math.inf if args.rail is None else args.rail, step=args.h)

    def progress(done, total):
        sys.stderr.write(f"ipend.sweep: {done}/{total} tasks done\n")
        sys.stderr.flush()

    table = s.run(threads=args.threads, local_cluster=args.local_cluster, scheduler=args.scheduler,
                  points_per_task=args.task_points, progress=progress if args.progress else None,
                  timeout=args.timeout)
    if args.output:
        write_csv(table, args.output)
    else:
        try:
            sys.stdout.write(csv_text(table))
            sys.stdout.flush()
        except OSError as e:
            raise InvalidArgument(f"standard output: cannot write: {e.strerror}") from None
    if args.plot:
        write_plot(table, s.grid_names, args.plot, os.path.basename(args.model))
    if args.report:
        k, n = int(np.sum(table["success"])), len(table["success"])
        lo, hi = wilson_interval(k, n)
        sys.stderr.write(f"ipend.sweep: {k} of {n} points succeed ({100 * k / n:.1f} %), 95 % Wilson interval "
                         f"{100 * lo:.1f}-{100 * hi:.1f} %\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
