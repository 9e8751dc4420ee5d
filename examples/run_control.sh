#!/bin/sh
# SPDX-License-Identifier: MIT
# Builds and runs the control examples, then plots them (docs/CONTROL.md):
#   examples/run_control.sh [OUTDIR]     (default results/control; build dir: $BUILD or build)
# OUTDIR gets balance_{single,double,triple}.csv, balance_summary.csv, region.csv and
# control_balance.png, control_scaling.png, control_region.png.
set -eu
cd "$(dirname "$0")/.."
out=${1:-results/control}
build=${BUILD:-build}

[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j2 --target control_balance control_region
mkdir -p "$out"
"$build/examples/control_balance" "$out"
"$build/examples/control_region" "$out"
for plot in control_balance control_scaling control_region; do
  gnuplot -e "dir='$out'" "examples/plots/$plot.gp"
done
echo "wrote $out/control_balance.png $out/control_scaling.png $out/control_region.png"
