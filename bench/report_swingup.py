#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Prints the swing-up benchmark (bench_swingup.cpp's JSON) as the Markdown table of
docs/SWINGUP.md: solve times against the swing-up targets, autodiff against analytic, and the
solve time in units of the same run's forward-dynamics call."""
import json
import sys

TARGET_MS = {"single": 20.0, "double": 200.0, "triple": 2000.0}
MULTI_TARGET_MS = {"single": 50.0, "double": 500.0, "triple": 2000.0}


def main(path):
    runs = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        _, system, variant = b["name"].split("/")[:3]
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
        # Wall time for the multi-start (its threads' CPU time adds up), CPU time for the rest.
        key = "real_time" if variant.startswith("multi_start") else "cpu_time"
        runs.setdefault(system, {})[variant] = (b[key] * unit, b)
    print("| system | iterations | cost | analytic, run-time n [ms] | analytic, `Model<double, n>` [ms]"
          " | target [ms] | autodiff [ms] | autodiff / analytic | forward dynamics [ns]"
          " | solve / forward dynamics |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for system in ("single", "double", "triple"):
        r = runs.get(system)
        if not r:
            continue
        a, b = r["analytic"]
        f = r["analytic_fixed_n"][0]
        ad = r["autodiff"][0]
        fd = r["forward_dynamics"][0]
        print(f"| {system} | {int(b['iterations'])} | {b['cost']:.4f} | {a:.1f} | {f:.1f} | "
              f"{TARGET_MS[system]:.0f} | {ad:.0f} | {ad / a:.1f}x | {fd * 1e6:.1f} | "
              f"{a / fd:.3g} |")
    # The default swing-up: the multi-start (every start, then the plan's gains), wall time.
    print()
    print("| system | starts (converged) | J of the plan | J from u = 0 | 1 thread [ms] | all cores [ms]"
          " | target [ms] | all cores / forward dynamics |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for system in ("single", "double", "triple"):
        r = runs.get(system)
        if not r or "multi_start_1_thread" not in r:
            continue
        one, b = r["multi_start_1_thread"]
        every = r["multi_start_all_cores"][0]
        fd = r["forward_dynamics"][0]
        print(f"| {system} | {int(b['starts'])} ({int(b['converged_starts'])}) | {b['cost']:.4f} | "
              f"{r['analytic'][1]['cost']:.4f} | {one:.0f} | {every:.0f} | {MULTI_TARGET_MS[system]:.0f} | "
              f"{every / fd:.3g} |")


if __name__ == "__main__":
    main(sys.argv[1])
