# SPDX-License-Identifier: MIT
"""The sweeps' throughput (docs/SWEEPS.md): points per second in-process on 1 and 2 threads and
on a Dask LocalCluster of 1 and 2 worker processes (the cluster started before the clock), the
scaling efficiency from 1 to 2 workers, the per-task overhead of Dask and of the in-process pool
(tasks of one very short point), and a projection of a 10^6-point sweep on 100 workers from these
figures. Every figure comes from this run, on this machine.

    PYTHONPATH=<build>/python python3 bench/bench_sweep.py [--quick]
"""

import argparse
import math
import os
import sys
import time

import ipend
import ipend.sweep as sw

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def workload(model, points_side, t_end):
    c = sw.lqr_controller(model, q_diag=[10, 100, 100, 1, 1, 1], r=0.1, u_max=60)
    return sw.Sweep(model, c, grid=[f"theta1=-0.4:0.4:{points_side}", f"theta2=-0.4:0.4:{points_side}"],
                    t_end=t_end)


def timed(f, repeat):
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a smaller workload (a smoke run)")
    args = ap.parse_args()
    model = ipend.Model.from_file(os.path.join(ROOT, "examples", "models", "double.json"))
    side, t_end, repeat = (21, 4.0, 1) if args.quick else (61, 10.0, 3)
    s = workload(model, side, t_end)
    per_point = timed(lambda: s.run(threads=1, points_per_task=s.points), 1) / s.points
    task_points = max(1, math.ceil(0.1 / per_point))  # tasks of ~100 ms
    print(f"workload: double.json, LQR, {s.points} points of {t_end:g} s (RK4, h = 1 ms), "
          f"{1e3 * per_point:.3f} ms per point on one core; tasks of {task_points} points "
          f"(~{1e3 * task_points * per_point:.0f} ms)")
    rows = []
    for threads in (1, 2):
        t = timed(lambda: s.run(threads=threads, points_per_task=task_points), repeat)
        rows.append((f"in-process, {threads} thread{'s' if threads > 1 else ''}", s.points / t))
    from dask.distributed import Client, LocalCluster
    dask_rate = {}
    overhead = {}
    tiny = sw.Sweep(model, sw.open_loop(model, step=1e-3), grid=["theta1=-0.1:0.1:400"], t_end=1e-3)
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.wait_for_workers(workers)
            s.run(client=client, points_per_task=task_points)  # warm-up: imports on every worker
            t = timed(lambda: s.run(client=client, points_per_task=task_points), repeat)
            dask_rate[workers] = s.points / t
            rows.append((f"Dask LocalCluster, {workers} worker{'s' if workers > 1 else ''}", dask_rate[workers]))
            if workers == 1:
                overhead["dask"] = timed(lambda: tiny.run(client=client, points_per_task=1), repeat) / tiny.points
    overhead["in-process"] = timed(lambda: tiny.run(threads=1, points_per_task=1), repeat) / tiny.points
    width = max(len(r[0]) for r in rows)
    for name, rate in rows:
        print(f"{name:<{width}}  {rate:10.0f} points/s")
    efficiency = dask_rate[2] / (2 * dask_rate[1])
    print(f"scaling efficiency, 1 -> 2 Dask workers: {100 * efficiency:.1f} % (target >= 85 %)")
    print(f"per-task overhead: Dask {1e3 * overhead['dask']:.2f} ms, in-process pool "
          f"{1e3 * overhead['in-process']:.3f} ms (tasks of one point of 1 ms)")
    # 10^6 points, 100 workers, tasks of ~100 ms. The measured per-task overhead (one worker, a
    # round trip of a task with no work) is paid by the workers in parallel when the scheduler
    # keeps up, and at worst serially by the scheduler: the two bounds.
    points, workers = 1e6, 100
    tasks = math.ceil(points / task_points)
    parallel = (points * per_point + tasks * overhead["dask"]) / (workers * efficiency)
    serial = points * per_point / (workers * efficiency) + tasks * overhead["dask"]
    print(f"projection, 10^6 points on 100 workers: {tasks} tasks of {task_points} points; "
          f"{parallel:.1f} s with the task overhead spread over the workers, {serial:.1f} s if the "
          f"scheduler paid all of it in series")
    return 0


if __name__ == "__main__":
    sys.exit(main())
