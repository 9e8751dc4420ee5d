#!/bin/sh
# SPDX-License-Identifier: MIT
# Builds and runs the control examples, then plots and animates them (docs/CONTROL.md,
# docs/SWINGUP.md):
#   examples/run_control.sh [OUTDIR]     (default results/control; build dir: $BUILD or build)
# OUTDIR gets balance_{single,double,triple}.csv, balance_summary.csv, region.csv,
# plan_{single,double,triple}.csv and swingup_{single,double,triple}.csv (the swing-up plans and
# their replays on the nonlinear model), swingup_summary.csv, control_balance.png,
# control_scaling.png, control_region.png, control_swingup.png and one GIF per swing-up
# (swingup_{single,double,triple}.gif); docs/swingup_{single,triple}.gif are regenerated too.
set -eu
cd "$(dirname "$0")/.."
out=${1:-results/control}
build=${BUILD:-build}

[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake -S . -B "$build" -DIPEND_BUILD_CLI=ON -DIPEND_BUILD_EXAMPLES=ON >/dev/null
cmake --build "$build" -j2 --target control_balance control_region swingup ipend
mkdir -p "$out"
"$build/examples/control_balance" "$out"
"$build/examples/control_region" "$out"
"$build/examples/swingup" "$out"
for plot in control_balance control_scaling control_region swingup; do
  gnuplot -e "dir='$out'" "examples/plots/$plot.gp"
done
for system in single:quanser_ip02 double:bogdanov triple:triple_ilmenau; do
  name=${system%%:*}
  "$build/src/ipend" animate "$out/swingup_$name.csv" --model "examples/models/${system#*:}.json" \
    -o "$out/swingup_$name.gif"
done
# The README's and docs/SWINGUP.md's small GIFs: the first 4 s, 480x270 at 20 fps.
for system in single:quanser_ip02 triple:triple_ilmenau; do
  name=${system%%:*}
  awk -F, 'NR == 1 || $1 <= 4.0' "$out/swingup_$name.csv" >"$out/swingup_${name}_4s.csv"
  "$build/src/ipend" animate "$out/swingup_${name}_4s.csv" --model "examples/models/${system#*:}.json" \
    --width 480 --height 270 --fps 20 -o "docs/swingup_$name.gif"
done
echo "wrote $out/control_balance.png $out/control_scaling.png $out/control_region.png" \
  "$out/control_swingup.png $out/swingup_{single,double,triple}.gif"
