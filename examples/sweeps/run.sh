#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# docs/SWEEPS.md's examples: (1) the region of attraction of an LQR balance of the cart-pole
# (examples/models/single.json, ±20 N, 20 ms samples) over a 61 × 61 grid of theta1 and x offsets,
# with its success map; (2) a Monte Carlo of the single pendulum's swing-up plan (Quanser IP02
# model, ±8.6 N, |x| ≤ 0.35 m) on 400 plants drawn with the masses within ±10 % and then with the
# masses and the cart damping within ±30 %, the success rate with its 95 % Wilson interval. Prints
# one line per sweep and fails (with IPEND_CHECK_DOC=FILE) unless FILE quotes each as printed.
#
#   examples/sweeps/run.sh [IPEND] [PYTHONPATH] [OUT]   IPEND: the CLI (default build/src/ipend),
#       PYTHONPATH: the folder holding the ipend package (default build/python),
#       OUT: the folder of the results (default results/sweeps)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
ipend="${1:-$root/build/src/ipend}"
export PYTHONPATH="${2:-$root/build/python}"
out="${3:-$root/results/sweeps}"
[ -x "$ipend" ] || { echo "run.sh: no ipend CLI at $ipend (build it, or give its path)" >&2; exit 2; }
# The interpreter: IPEND_PYTHON, else the first of python3 and /usr/bin/python3 that has numpy.
py="${IPEND_PYTHON:-}"
if [ -z "$py" ]; then
  for candidate in python3 /usr/bin/python3; do
    if "$candidate" -c "import numpy" 2>/dev/null; then py="$candidate"; break; fi
  done
fi
[ -n "$py" ] || { echo "run.sh: no python3 with numpy (install python3-numpy)" >&2; exit 2; }
mkdir -p "$out"
lines="$out/summary.txt"
: > "$lines"
single="$root/examples/models/single.json"
"$py" -m ipend.sweep "$single" --lqr --q-diag 10,100,1,1 --r 0.1 --sample-time 0.02 --u-max 20 \
  --grid theta1=-1.5:1.5:61 --grid x=-2:2:61 --t-end 6 --rail 3 -o "$out/region.csv" \
  --plot "$out/region.png" --report 2>&1 | sed 's/^ipend.sweep: /cart-pole LQR region of attraction: /' | tee -a "$lines"
model="$root/examples/models/quanser_ip02.json"
"$ipend" swingup "$model" --t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35 -q -o "$out/plan.csv"
for spread in 0.1 0.3; do
  lo=$(awk -v s="$spread" 'BEGIN { print 1 - s }') hi=$(awk -v s="$spread" 'BEGIN { print 1 + s }')
  vary=(--vary "links.*.mass=uniform:$lo:$hi" --vary "cart.mass=uniform:$lo:$hi")
  label="masses"
  if [ "$spread" = 0.3 ]; then vary+=(--vary "cart.damping=uniform:$lo:$hi"); label="masses and cart damping"; fi
  "$py" -m ipend.sweep "$model" --controller "$out/plan.csv" --u-max 8.6 "${vary[@]}" --samples 400 --seed 1 \
    --t-end 5 --tol 0.02 --rail 0.4 -o "$out/swingup_${spread}.csv" --report 2>&1 |
    sed "s/^ipend.sweep: /swing-up plan, $label within ±${spread#0.}0 %: /" | tee -a "$lines"
done
if [ -n "${IPEND_CHECK_DOC:-}" ]; then
  while IFS= read -r line; do
    grep -qF -- "$line" "$IPEND_CHECK_DOC" || { echo "run.sh: $IPEND_CHECK_DOC does not quote: $line" >&2; exit 1; }
  done < "$lines"
fi
