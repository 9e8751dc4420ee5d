#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: installs what is missing, builds the four experiment programs (Release), runs
# the paper's open-loop experiments (figures 5-8, docs/MODEL.md §9), writes one CSV per variant and
# one PNG per figure into one folder, plus one animated GIF (the first 10 s of figure 6's double
# pendulum with the sphere, `ipend animate`), and prints where they are.
#
#   examples/run.sh             results in ./results (or --out DIR)
#   examples/run.sh --docs      also regenerates the small docs/fig5.png … docs/fig8.png
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/results"
docs=0
while [ $# -gt 0 ]; do
  case "$1" in
    --docs) docs=1 ;;
    --out) [ $# -ge 2 ] || { echo "run.sh: --out needs a folder" >&2; exit 2; }; out="$2"; shift ;;
    -h|--help) sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run.sh: unknown argument '$1' (expected --docs, --out DIR)" >&2; exit 2 ;;
  esac
  shift
done

programs=(fig5_models fig6_weights fig7_references fig8_directions)
figures=(fig5 fig6 fig7 fig8)

bash "$root/cmake/install-deps.sh"
echo "== configuring and building (Release) in $root/build" >&2
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" -j2 --target "${programs[@]}" ipend >/dev/null

mkdir -p "$out"
out="$(cd "$out" && pwd)"
echo "== running the experiments" >&2
for p in "${programs[@]}"; do
  start=$(date +%s.%N)
  "$root/build/examples/$p" "$out"
  end=$(date +%s.%N)
  awk -v p="$p" -v s="$start" -v e="$end" 'BEGIN { printf "%s: %.3f s wall time (process)\n", p, e - s }'
done

# pngcairo when this gnuplot has it (Debian's gnuplot-nox does), else the libgd png terminal.
term=png
if echo 'set terminal' | gnuplot 2>&1 | grep -qw pngcairo; then term=pngcairo; fi
echo "== plotting with gnuplot ($term)" >&2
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
echo "== animating the first 10 s of fig6_sphere.csv (ipend animate)" >&2
first="$(mktemp)"
trap 'rm -f "$first"' EXIT
awk -F, 'NR == 1 || $1 <= 10' "$out/fig6_sphere.csv" >"$first"
"$root/build/src/ipend" animate "$first" --model "$root/examples/models/double_sphere.json" \
  -o "$out/fig6_sphere.gif"
echo "fig6_sphere.gif: $(ls -s --block-size=K "$out/fig6_sphere.gif" | cut -d' ' -f1)"

echo
echo "results in $out:"
(cd "$out" && ls fig*.csv fig*.png fig*.gif | sed 's/^/  /')
