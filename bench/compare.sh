#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Compares the speed of the working tree's library with BASE_COMMIT's in one run, on this machine:
# bench/compare_kernels.cpp is compiled against both include folders (g++ -O3 -DNDEBUG, CMake's
# Release), then the two programs run alternately ROUNDS times (default 5). For every kernel the
# figure is its time over forward dynamics' at the same n in the same program run. The table
# gives the median of that ratio for base and head and its change; a change beyond ±3 % is
# marked. Forward dynamics' own times are compared too (it runs the changed code as well). The programs are kept in BUILD (default build-bench-compare/).
#
#   bench/compare.sh BASE_COMMIT [ROUNDS]
set -euo pipefail
[ $# -ge 1 ] && [ $# -le 2 ] || { echo "usage: bench/compare.sh BASE_COMMIT [ROUNDS]" >&2; exit 2; }
cd "$(dirname "$0")/.."
root=$PWD
rounds=${2:-5}
sha=$(git rev-parse --verify --quiet "$1^{commit}") || { echo "bench/compare.sh: $1: not a commit" >&2; exit 2; }
build=${BUILD:-$root/build-bench-compare}
mkdir -p "$build/base-${sha:0:12}"
[ -d "$build/base-${sha:0:12}/include" ] || git archive "$sha" include | tar -x -C "$build/base-${sha:0:12}"
compile() {  # include folder, program
  g++ -std=c++17 -O3 -DNDEBUG -I "$1" -isystem /usr/include/eigen3 "$root/bench/compare_kernels.cpp" \
    -o "$2" -lbenchmark -lpthread
}
echo "== compiling against $sha and the working tree" >&2
compile "$build/base-${sha:0:12}/include" "$build/base" &
compile "$root/include" "$build/head"
wait
for ((r = 1; r <= rounds; r++)); do
  for side in base head; do
    "$build/$side" --benchmark_min_time=0.1 --benchmark_format=json >"$build/$side-$r.json" 2>/dev/null
  done
  echo "   round $r of $rounds" >&2
done
python3 - "$build" "$rounds" <<'PY'
import json, statistics, sys
build, rounds = sys.argv[1], int(sys.argv[2])
def ratios(side):
    per = {}
    for r in range(1, rounds + 1):
        rows = json.load(open(f"{build}/{side}-{r}.json"))["benchmarks"]
        t = {b["name"]: b["cpu_time"] for b in rows}
        for name, value in t.items():
            kernel, n = name.split("/")
            per.setdefault(name, []).append(value / t[f"fd/{n}"])
    return {k: statistics.median(v) for k, v in per.items()}
def fd_times(side):
    per = {}
    for r in range(1, rounds + 1):
        for b in json.load(open(f"{build}/{side}-{r}.json"))["benchmarks"]:
            if b["name"].startswith("fd/"):
                per.setdefault(b["name"], []).append(b["cpu_time"])
    return {k: statistics.median(v) for k, v in per.items()}
base, head = ratios("base"), ratios("head")
fd_base, fd_head = fd_times("base"), fd_times("head")
# Forward dynamics itself runs the changed code too, so its own time is compared directly (the
# two programs alternate, so drifts of the machine hit both).
for name in fd_base:
    print(f"{name:<18} base {fd_base[name]:9.1f} ns, head {fd_head[name]:9.1f} ns: "
          f"{100 * (fd_head[name] / fd_base[name] - 1):+.1f}%")
print(f"{'kernel/n':<18} {'base t/fd':>10} {'head t/fd':>10} {'change':>8}")
worst = 0.0
for name in base:
    if name.startswith("fd/"):
        continue
    change = head[name] / base[name] - 1
    worst = max(worst, abs(change))
    mark = "  <-- beyond 3 %" if abs(change) > 0.03 else ""
    print(f"{name:<18} {base[name]:>10.4f} {head[name]:>10.4f} {100 * change:>+7.1f}%{mark}")
print(f"largest change {100 * worst:.1f} % over {rounds} rounds")
PY
