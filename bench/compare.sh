#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Compares the speed of the working tree's library with BASE_COMMIT's in one run, on this machine:
# bench/compare_kernels.cpp is compiled against both include folders (g++ -O3 -DNDEBUG, CMake's
# Release), then the two programs run alternately ROUNDS times (default 5), 5 repetitions of every
# benchmark each time. Each kernel's time is its fastest repetition over all rounds (the least
# disturbed by the rest of the machine), and the figure is that time over forward dynamics' at
# the same n, for base and head, with its change; a change beyond ±3 % is marked. Forward
# dynamics' own times are compared too (it runs the changed code as well). The programs are kept in BUILD (default build-bench-compare/).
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
    "$build/$side" --benchmark_min_time=0.05 --benchmark_repetitions=5 --benchmark_format=json \
      >"$build/$side-$r.json" 2>/dev/null
  done
  echo "   round $r of $rounds" >&2
done
python3 - "$build" "$rounds" <<'PY'
import json, sys
build, rounds = sys.argv[1], int(sys.argv[2])
def fastest(side):
    """The fastest repetition of each benchmark over every round: the time least disturbed by
    the rest of the machine (on a shared VM one run's times can differ by half from the next)."""
    best = {}
    for r in range(1, rounds + 1):
        for b in json.load(open(f"{build}/{side}-{r}.json"))["benchmarks"]:
            if b.get("run_type") == "aggregate":
                continue
            best[b["name"]] = min(best.get(b["name"], float("inf")), b["cpu_time"])
    return best
base, head = fastest("base"), fastest("head")
# Forward dynamics runs the changed code too, so its own time is compared directly.
for name in base:
    if name.startswith("fd/"):
        print(f"{name:<18} base {base[name]:9.1f} ns, head {head[name]:9.1f} ns: "
              f"{100 * (head[name] / base[name] - 1):+.1f}%")
print(f"{'kernel/n':<18} {'base t/fd':>10} {'head t/fd':>10} {'change':>8}")
worst = 0.0
for name in base:
    if name.startswith("fd/"):
        continue
    n = name.split("/")[1]
    rb, rh = base[name] / base[f"fd/{n}"], head[name] / head[f"fd/{n}"]
    change = rh / rb - 1
    worst = max(worst, abs(change))
    mark = "  <-- beyond 3 %" if abs(change) > 0.03 else ""
    print(f"{name:<18} {rb:>10.4f} {rh:>10.4f} {100 * change:>+7.1f}%{mark}")
print(f"largest change of a ratio {100 * worst:.1f} % ({rounds} rounds of 5 repetitions, fastest of each)")
PY
