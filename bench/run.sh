#!/bin/sh
# SPDX-License-Identifier: MIT
# Builds and runs ipend's benchmark suite, then regenerates the tables of docs/PERFORMANCE.md and
# docs/perf_time_vs_n.png. Usage: bench/run.sh [extra Google Benchmark flags, e.g.
# --benchmark_filter=fd_]. Environment: BUILD_DIR (default build), MIN_TIME (default 0.05 s per
# benchmark; the whole suite then takes a few minutes).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DIPEND_BUILD_BENCHMARKS=ON >/dev/null
cmake --build "$build" -j2 --target ipend_bench

cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
release_flags=$(sed -n 's/^CMAKE_CXX_FLAGS_RELEASE:[A-Z]*=//p' "$build/CMakeCache.txt")
eigen=$(sed -n 's/^Eigen3_DIR:[A-Z]*=//p' "$build/CMakeCache.txt")
flags="$("$cxx" --version | head -n 1), \`$release_flags -std=c++17\` (CMake Release, no -march)"

# Compile time of one translation unit that includes <ipend/ipend.hpp> and calls forward dynamics.
compile=$(python3 - "$cxx" -O2 -std=c++17 -I "$root/include" -isystem /usr/include/eigen3 -c \
  "$root/bench/compile_time.cpp" -o "$build/compile_time.o" <<'PY'
import resource, subprocess, sys, time
t = time.time()
subprocess.run(sys.argv[1:], check=True)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print(f"{r.ru_utime + r.ru_stime:.2f} {time.time() - t:.2f}")
PY
)
echo "compile time at -O2 (CPU s, wall s): $compile (Eigen config: $eigen)"

"$build/bench/ipend_bench" --benchmark_min_time="${MIN_TIME:-0.05}" \
  --benchmark_out="$build/bench.json" --benchmark_out_format=json "$@"
python3 "$root/bench/report.py" "$build/bench.json" "$root/docs" "$compile" "$flags"
echo "wrote $root/docs/PERFORMANCE.md and $root/docs/perf_time_vs_n.png"

# The swing-up benchmark (docs/SWINGUP.md's speed table).
cmake --build "$build" -j2 --target ipend_bench_swingup
"$build/bench/ipend_bench_swingup" --benchmark_min_time=0.5 \
  --benchmark_out="$build/bench_swingup.json" --benchmark_out_format=json >/dev/null
python3 "$root/bench/report_swingup.py" "$build/bench_swingup.json"

# The identification benchmark (docs/IDENTIFY.md's speed figures): identify vs one replay.
cmake --build "$build" -j2 --target ipend_bench_identify
"$build/bench/ipend_bench_identify" --benchmark_min_time=1 --benchmark_format=json \
  --benchmark_out="$build/bench_identify.json" --benchmark_out_format=json >/dev/null
python3 - "$build/bench_identify.json" <<'PY'
import json, sys
b = {x["name"]: x for x in json.load(open(sys.argv[1]))["benchmarks"]}
for n in ("double", "triple"):
    t, r = b[f"identify/{n}"]["real_time"], b[f"identify/{n}/replay"]["real_time"]
    print(f"identify {n}: {t:.0f} ms = {t / r:.1f} x one replay of the data ({r:.1f} ms)")
PY
