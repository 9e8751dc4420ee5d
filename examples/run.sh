#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: installs what is missing of its own package set (cmake/install-deps.sh main),
# builds the four experiment programs and animation_script (Release, examples only), runs the
# paper's open-loop experiments (figures 5-8, docs/MODEL.md §9), writes one CSV per variant and
# one PNG per figure into one folder, plus one animated GIF (the first 10 s of figure 6's double
# pendulum with the sphere), and prints where they are.
#
#   examples/run.sh             results in ./results (or --out DIR)
#   examples/run.sh --docs      also regenerates the small docs/fig5.png … docs/fig8.png
#
# The GIF is `ipend animate`'s (byte-identical), without compiling the command-line tool for one
# animation (its two unity TUs: ~110 s of CPU): animation_script writes the same gnuplot script
# from the library's ipend/io/animation.hpp, and gnuplot runs it as the CLI does (the script as
# its argument, the GIF on its standard output). None of the five programs links the control
# instantiations (examples/CMakeLists.txt). The tool is built on its own: README, "The two
# commands", which also gives the measured times.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/results"
docs=0
while [ $# -gt 0 ]; do
  case "$1" in
    --docs) docs=1 ;;
    --out) [ $# -ge 2 ] || { echo "run.sh: --out needs a folder" >&2; exit 2; }; out="$2"; shift ;;
    -h|--help) sed -n '3,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run.sh: unknown argument '$1' (expected --docs, --out DIR)" >&2; exit 2 ;;
  esac
  shift
done

programs=(fig5_models fig6_weights fig7_references fig8_directions)
figures=(fig5 fig6 fig7 fig8)

# Each phase's start on stderr, in seconds since the script started (bash's SECONDS).
phase() { echo "== $1 [${SECONDS} s]" >&2; }

phase "installing what is missing of the main job's packages (cmake/install-deps.sh main)"
bash "$root/cmake/install-deps.sh" main
# The examples only: the CLI, the tests, the Python package and the benchmarks need packages
# outside the main set (CLI11, doctest, MuJoCo, pybind11 …), so they are switched off explicitly
# (a build/ configured before with them on is switched back; examples/run_control.sh turns the
# CLI on again in the same folder).
phase "configuring (Release, examples only) in $root/build"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DIPEND_BUILD_EXAMPLES=ON \
  -DIPEND_BUILD_CLI=OFF -DIPEND_BUILD_TESTS=OFF -DIPEND_BUILD_PYTHON=OFF \
  -DIPEND_BUILD_BENCHMARKS=OFF >/dev/null
phase "building ${programs[*]} animation_script"
cmake --build "$root/build" -j2 --target "${programs[@]}" animation_script >/dev/null

mkdir -p "$out"
out="$(cd "$out" && pwd)"
phase "running the experiments"
for p in "${programs[@]}"; do
  start=$(date +%s.%N)
  "$root/build/examples/$p" "$out"
  end=$(date +%s.%N)
  awk -v p="$p" -v s="$start" -v e="$end" 'BEGIN { printf "%s: %.3f s wall time (process)\n", p, e - s }'
done

# pngcairo when this gnuplot has it (Debian's gnuplot-nox does), else the libgd png terminal.
term=png
if echo 'set terminal' | gnuplot 2>&1 | grep -qw pngcairo; then term=pngcairo; fi
phase "plotting with gnuplot ($term)"
for f in "${figures[@]}"; do
  gnuplot -e "fig='$f'; dir='$out'; term='$term'" "$root/examples/plots/figure.gp"
done
if [ "$docs" -eq 1 ]; then
  for f in "${figures[@]}"; do
    gnuplot -e "fig='$f'; dir='$out'; term='$term'; out='$root/docs/$f.png'; width=760; panel=200; fontsize=9" \
      "$root/examples/plots/figure.gp"
  done
  echo "docs figures: $(cd "$root/docs" && ls -s --block-size=K fig5.png fig6.png fig7.png fig8.png | tr '\n' ' ')"
fi

# The first 10 s of figure 6's double pendulum with the sphere (the fall and the large swings;
# the whole 30 s run would be ~1.5 MB), real time at 25 frames/s, ~0.5 MB.
phase "animating the first 10 s of fig6_sphere.csv (animation_script | gnuplot)"
first="" script="" gif=""
trap 'rm -f "$first" "$script" "$gif"' EXIT
first="$(mktemp)" script="$(mktemp)" gif="$(mktemp "$out/.fig6_sphere.gif.XXXXXX")"
awk -F, 'NR == 1 || $1 <= 10' "$out/fig6_sphere.csv" >"$first"
"$root/build/examples/animation_script" "$first" "$root/examples/models/double_sphere.json" >"$script"
gnuplot "$script" </dev/null >"$gif" || { echo "run.sh: gnuplot failed on the animation script" >&2; exit 1; }
[ "$(head -c 6 "$gif")" = GIF89a ] ||
  { echo "run.sh: gnuplot wrote no GIF (does it have the gif terminal? \`echo 'set terminal' | gnuplot\`)" >&2; exit 1; }
mv "$gif" "$out/fig6_sphere.gif"
echo "fig6_sphere.gif: $(ls -s --block-size=K "$out/fig6_sphere.gif" | cut -d' ' -f1)"

phase "done"
echo
echo "results in $out:"
(cd "$out" && ls fig*.csv fig*.png fig*.gif | sed 's/^/  /')
