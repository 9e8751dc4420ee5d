# SPDX-License-Identifier: MIT
"""ipend.sweep: the region of attraction against a closed loop integrated here (the cart-pole's
equations derived by hand, numpy RK4), the Monte Carlo draws, bit-identical tables in-process, on
a LocalCluster and through a scheduler with separately started workers (one of them killed
mid-sweep), the plan controller, and the command line's errors."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import ipend
import ipend.sweep as sw

from conftest import MODELS

SINGLE = os.path.join(MODELS, "single.json")
DOUBLE = os.path.join(MODELS, "double.json")
TRIPLE = os.path.join(MODELS, "triple_ilmenau.json")
LQR = ["--lqr", "--q-diag", "10,100,1,1", "--r", "0.1", "--u-max", "20"]


def cart_pole_qdd(z, F):
    """examples/models/single.json by hand: a thin rod (c = L/2, J = mL²/12) at angle φ from up,
    clockwise, on a cart with viscous damping: T = ½(m0+m1)ẋ² + m1 c cos φ ẋφ̇ + ½(m1c²+J)φ̇²,
    V = m1 g c cos φ. Rows of z (B, 4), F (B,) -> (ẍ, φ̈) (B, 2)."""
    m0, m1, L, d0, d1, g = 0.5, 0.2, 0.5, 0.5, 0.005, 9.81
    c, J = L / 2, m1 * L * L / 12
    p, xd, pd = z[:, 1], z[:, 2], z[:, 3]
    a, b, e = m0 + m1, m1 * c * np.cos(p), m1 * c * c + J
    r1 = F - d0 * xd + m1 * c * np.sin(p) * pd ** 2
    r2 = m1 * g * c * np.sin(p) - d1 * pd
    det = a * e - b * b
    return np.stack([(e * r1 - b * r2) / det, (a * r2 - b * r1) / det], axis=1)


def closed_loop_here(z0, K, Ts, u_max, t_end, h):
    """The sampled LQR loop integrated here: u_k = clamp(-K (z - 0), ±u_max) (the angle wrapped)
    at t_k = k Ts, held; classic RK4 with ceil(Ts/h) equal steps per sample. Final states (B, 4)."""
    z = z0.copy()
    samples = math.ceil(t_end / Ts * (1 - 1e-12))
    steps = math.ceil(Ts / h * (1 - 1e-12))
    dt = Ts / steps

    def f(z, u):
        return np.concatenate([z[:, 2:], cart_pole_qdd(z, u)], axis=1)

    for _ in range(samples):
        e = z.copy()
        e[:, 1] = (e[:, 1] + np.pi) % (2 * np.pi) - np.pi
        u = np.clip(-(e @ K.ravel()), -u_max, u_max)
        for _ in range(steps):
            k1 = f(z, u)
            k2 = f(z + dt / 2 * k1, u)
            k3 = f(z + dt / 2 * k2, u)
            k4 = f(z + dt * k3, u)
            z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


def test_region_of_attraction_agrees_with_a_loop_integrated_here():
    model = ipend.Model.from_file(SINGLE)
    c = sw.lqr_controller(model, q_diag=[10, 100, 1, 1], r=0.1, sample_time=0.02, u_max=8.0)
    s = sw.Sweep(model, c, grid=["theta1=-1.4:1.4:15", "theta1_dot=-3:3:9"], t_end=4.0, tol=0.01, step=5e-3)
    table = s.run()
    assert list(table) == ["theta1", "theta1_dot", "success", "peak_u", "peak_x", "final_error"]
    # The grid in order: theta1 outer, theta1_dot inner (the last axis fastest).
    th, thd = np.meshgrid(np.linspace(-1.4, 1.4, 15), np.linspace(-3, 3, 9), indexing="ij")
    assert np.array_equal(table["theta1"], th.ravel()) and np.array_equal(table["theta1_dot"], thd.ravel())
    z0 = np.zeros((th.size, 4))
    z0[:, 1], z0[:, 3] = th.ravel(), thd.ravel()
    zf = closed_loop_here(z0, c["K"], 0.02, 8.0, 4.0, 5e-3)
    wrapped = zf.copy()
    wrapped[:, 1] = np.abs((wrapped[:, 1] + np.pi) % (2 * np.pi) - np.pi)
    error = np.max(np.abs(wrapped), axis=1)
    success_here = error <= 0.01
    assert 0.2 < success_here.mean() < 0.8  # both outcomes on the grid, so the map says something
    assert np.array_equal(table["success"], success_here)
    ok = success_here  # converging runs: the two integrations agree to rounding
    assert np.allclose(table["final_error"][ok], error[ok], rtol=1e-7, atol=1e-10)
    assert np.all(table["peak_u"] <= 8.0) and np.any(table["peak_u"] == 8.0)


def test_the_cut_into_tasks_and_the_threads_change_no_bit():
    model = ipend.Model.from_file(DOUBLE)
    c = sw.lqr_controller(model, q_diag=[10, 100, 100, 1, 1, 1], r=0.1, u_max=60)
    s = sw.Sweep(model, c, grid=["theta1=-0.3:0.3:7", "theta2=-0.3:0.3:5"], t_end=3, rail=0.8)
    ref = sw.csv_text(s.run(threads=1, points_per_task=35))
    for threads, per in ((2, 1), (2, 4), (1, 13), (0, None)):
        assert sw.csv_text(s.run(threads=threads, points_per_task=per)) == ref


def test_monte_carlo_draws_depend_on_seed_and_sample_alone():
    model = ipend.Model.from_file(TRIPLE)
    c = sw.open_loop(model, at="downward")
    vary = ["links.*.mass=uniform:0.9:1.1", "cart.mass=normal:1:0.05"]
    a = sw.Sweep(model, c, vary=vary, samples=6, seed=4, t_end=0.5).run()
    b = sw.Sweep(model, c, vary=vary, samples=3, seed=4, t_end=0.5).run()
    names = ["sample", "links.1.mass_factor", "links.2.mass_factor", "links.3.mass_factor", "cart.mass_factor"]
    assert list(a)[:5] == names
    for k in a:  # the first samples do not depend on how many follow
        assert np.array_equal(a[k][:3], b[k])
    f = np.stack([a[n] for n in names[1:4]])
    assert np.all((f >= 0.9) & (f <= 1.1)) and len(np.unique(f)) == f.size  # each link drawn on its own
    other = sw.Sweep(model, c, vary=vary, samples=3, seed=5, t_end=0.5).run()
    assert not np.array_equal(other["cart.mass_factor"], b["cart.mass_factor"])


def test_a_monte_carlo_point_is_the_run_of_the_model_scaled_by_hand():
    model = ipend.Model.from_file(DOUBLE)
    c = sw.lqr_controller(model, q_diag=[10, 100, 100, 1, 1, 1], r=0.1, u_max=60)
    vary = ["links.2.length=uniform:0.8:1.2", "cart.damping=uniform:0.5:2"]
    grid = ["theta1=-0.2:0.2:3"]
    t = sw.Sweep(model, c, grid=grid, vary=vary, samples=4, seed=9, t_end=2).run()
    d = json.load(open(DOUBLE))
    for s in range(4):
        rows = t["sample"] == s
        f_len, f_damp = t["links.2.length_factor"][rows][0], t["cart.damping_factor"][rows][0]
        scaled = json.loads(json.dumps(d))
        scaled["links"][1]["length"] = d["links"][1]["length"] * f_len
        scaled["cart"]["damping"] = d["cart"]["damping"] * f_damp
        # The nominal controller on the scaled plant (robustness: the gain is not redesigned).
        one = sw.Sweep(ipend.Model.from_dict(scaled), c, grid=grid, t_end=2).run()
        for k in sw.RESULT_COLUMNS:
            assert np.array_equal(one[k], t[k][rows]), (s, k)


def write_plan_csv(path, K, dt, rows):
    """The LQR as a plan file of `rows` rows (io/plan_csv.hpp's columns), written here."""
    header = "t,x,theta1,x_dot,theta1_dot,u,k0,k1,k2,k3"
    lines = [header] + [",".join([repr(k * dt), "0", "0", "0", "0", "0"] + [repr(v) for v in K.ravel()])
                        for k in range(rows)]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def test_a_plan_file_replays_as_its_controller(tmp_path):
    model = ipend.Model.from_file(SINGLE)
    c = sw.lqr_controller(model, q_diag=[10, 100, 1, 1], r=0.1, sample_time=0.02, u_max=8.0)
    path = str(tmp_path / "plan.csv")
    write_plan_csv(path, c["K"], 0.02, 3)
    p = sw.plan_controller(model, path, 8.0)
    assert p["dt"] == 0.02 and p["z"].shape == (3, 4)
    grid = ["theta1=-1:1:9"]
    a = sw.Sweep(model, c, grid=grid, t_end=3).run()
    b = sw.Sweep(model, p, grid=grid, t_end=3).run()
    for k in a:
        assert np.array_equal(a[k], b[k])
    # Without --t-end a plan runs to its end (3 rows of 0.02 s).
    assert sw.Sweep(model, p, grid=grid).t_end == pytest.approx(0.06)


def cli(*args, timeout=120, **kw):
    return subprocess.run([sys.executable, "-m", "ipend.sweep", *args], capture_output=True, text=True,
                          timeout=timeout, **kw)


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A scheduler and two workers started as separate processes (as on several machines)."""
    pytest.importorskip("distributed")
    folder = tmp_path_factory.mktemp("dask")
    info = str(folder / "scheduler.json")
    env = dict(os.environ)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--port", "0",
                               "--no-dashboard", "--scheduler-file", info], cwd=folder, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while not os.path.exists(info) and time.time() < deadline:
            time.sleep(0.1)
        address = json.load(open(info))["address"]
        workers = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers",
                                     "1", "--nthreads", "1", "--no-dashboard", "--no-nanny"], cwd=folder, env=env,
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for _ in range(2)]
        procs += workers
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for p in reversed(procs):
            p.kill()
            p.wait()


def test_in_process_local_cluster_and_scheduler_give_the_same_bits_even_when_a_worker_dies(dask_cluster, tmp_path):
    address, workers = dask_cluster
    args = [DOUBLE, "--lqr", "--q-diag", "10,100,100,1,1,1", "--r", "0.1", "--u-max", "60", "--grid",
            "theta1=-0.4:0.4:21", "--grid", "theta2=-0.4:0.4:21", "--t-end", "6", "--h", "2.5e-4",
            "--task-points", "21"]
    out = {m: str(tmp_path / f"{m}.csv") for m in ("inproc", "local", "scheduler", "killed")}
    r = cli(*args, "-o", out["inproc"])
    assert r.returncode == 0, r.stderr
    r = cli(*args, "-o", out["local"], "--local-cluster", "2")
    assert r.returncode == 0, r.stderr
    r = cli(*args, "-o", out["scheduler"], "--scheduler", address)
    assert r.returncode == 0, r.stderr
    # Kill one of the two workers once the first tasks are back: Dask reruns its tasks elsewhere.
    p = subprocess.Popen([sys.executable, "-m", "ipend.sweep", *args, "-o", out["killed"], "--scheduler", address,
                          "--progress"], stderr=subprocess.PIPE, text=True)
    done_at_kill = None
    for line in p.stderr:
        if "tasks done" in line and done_at_kill is None:
            done_at_kill = int(line.split()[1].split("/")[0])
            workers[0].send_signal(signal.SIGKILL)
    assert p.wait(timeout=120) == 0
    assert done_at_kill is not None and done_at_kill < 21  # killed mid-sweep
    assert workers[0].wait(timeout=10) == -signal.SIGKILL
    text = open(out["inproc"]).read()
    assert len(text.splitlines()) == 1 + 21 * 21
    for m in ("local", "scheduler", "killed"):
        assert open(out[m]).read() == text, m


def test_the_map_is_a_png(tmp_path):
    png = str(tmp_path / "map.png")
    r = cli(SINGLE, *LQR, "--grid", "theta1=-1:1:5", "--grid", "x=-1:1:3", "--t-end", "1", "-o",
            str(tmp_path / "m.csv"), "--plot", png, "--report")
    assert r.returncode == 0, r.stderr
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    assert "points succeed" in r.stderr and "Wilson interval" in r.stderr


def test_wilson_interval_inverts_the_score_test():
    # Wilson's interval is the set of p whose score test accepts k of n: at each end
    # |k/n - p| = z sqrt(p (1 - p) / n) (z = 1.96 for 95 %).
    z = 1.959963984540054
    for k, n in ((8, 10), (3, 40), (97, 100)):
        for p in sw.wilson_interval(k, n):
            assert abs(k / n - p) == pytest.approx(z * math.sqrt(p * (1 - p) / n), rel=1e-12)
    assert sw.wilson_interval(0, 20)[0] == 0.0 and sw.wilson_interval(20, 20)[1] == 1.0


@pytest.mark.parametrize("extra, message", [
    (["--grid", "phi=-1:1:3"], "grid: 'phi' is not a state of this model"),
    (["--grid", "theta1=1:-1:3"], "grid: theta1: lo must be <= hi, got 1 > -1"),
    (["--grid", "theta1=-1:1:0"], "grid: theta1: count must be an integer >= 1, got 0"),
    (["--grid", "theta1=-1:1"], "grid: theta1: expected lo:hi:count, got '-1:1'"),
    (["--vary", "links.*.colour=uniform:0.9:1.1"], "vary: 'links.1.colour' is not a number the model file sets"),
    (["--vary", "cart.mass=uniform:1.1:0.9"], "vary: cart.mass: uniform factors need 0 < lo <= hi, got 1.1:0.9"),
    (["--vary", "links.3.mass=uniform:0.9:1.1"], "vary: 'links.3.mass': the model has links 1..1"),
    (["--samples", "10"], "samples: draws only what --vary names: give a --vary field"),
    (["--t-end", "nan"], "--t-end: must be > 0 and finite, got nan"),
    (["--plot", "m.png", "--grid", "x=-1:1:3"], "--plot: maps a 2-D grid: give exactly two --grid axes and no --vary"),
    (["-o", "/nonexistent-folder/x.csv"], "/nonexistent-folder/x.csv: cannot write"),
    (["--scheduler", "tcp://127.0.0.1:9", "--timeout", "2"], "scheduler: no Dask scheduler answers at 'tcp://127.0.0.1:9' within 2 s"),
    (["--bogus"], "unrecognized arguments: --bogus"),
])
def test_bad_input_is_one_line_and_exit_2(extra, message, tmp_path):
    t = time.time()
    r = cli(SINGLE, *LQR, "--t-end", "1", *extra, cwd=tmp_path, timeout=60)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr
    assert time.time() - t < 30


def test_options_that_need_another_are_refused():
    r = cli(SINGLE, "--q-diag", "1,1,1,1")
    assert r.returncode == 2 and "--q-diag sets up the LQR: give it with --lqr" in r.stderr
    r = cli(SINGLE, "--controller", "plan.csv")
    assert r.returncode == 2 and "--controller: give the plan's input bound with --u-max" in r.stderr
    with pytest.raises(ipend.InvalidArgument, match="grid: 'x' is given twice"):
        sw.Sweep(ipend.Model.from_file(SINGLE), sw.open_loop(ipend.Model.from_file(SINGLE)),
                 grid=["x=0:1:2", "x=0:1:2"])


def test_api_arguments_of_the_wrong_type_are_refused():
    model = ipend.Model.from_file(SINGLE)
    c = sw.open_loop(model)
    with pytest.raises(ipend.InvalidArgument, match="grid: expected a list of strings"):
        sw.Sweep(model, c, grid="theta1=-1:1:3")
    with pytest.raises(ipend.InvalidArgument, match="vary: expected a list of strings"):
        sw.Sweep(model, c, vary=[("cart.mass", 0.9, 1.1)])
    with pytest.raises(ipend.InvalidArgument, match="samples: must be an integer >= 1"):
        sw.Sweep(model, c, vary=["cart.mass=uniform:0.9:1.1"], samples=0)
    with pytest.raises(ipend.InvalidArgument, match="tol: must be >= 0 and finite, got -1"):
        sw.Sweep(model, c, tol=-1.0)


def test_an_output_that_is_a_fifo_is_written_into_and_stays_a_fifo(tmp_path):
    # A file renamed over /dev/null (as root) would replace the device: a FIFO stands in for it.
    import stat
    import threading
    fifo = str(tmp_path / "pipe")
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo).read()), daemon=True)
    reader.start()
    r = cli(SINGLE, *LQR, "--grid", "theta1=-0.1:0.1:3", "--t-end", "0.5", "-o", fifo)
    reader.join(timeout=30)
    assert r.returncode == 0, r.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert got and got[0].splitlines()[0] == "theta1,success,peak_u,peak_x,final_error"
    assert len(got[0].splitlines()) == 4
    assert sorted(os.listdir(tmp_path)) == ["pipe"]  # no scratch file left beside it
