#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# docs/SWINGUP.md's table of the multi-start: each case of the collocation check planned by
# `ipend swingup` (wall time, J, the winning start, how many starts converged), its plan replayed
# on the nonlinear model by `ipend simulate --controller` (dopri5) over the maneuver and a 5 s
# hold (peak |u|, peak |x|, the final-state error at the end), and the same problem with
# --single-start. Prints a Markdown table.
#
#   bench/swingup_cases.sh [IPEND]   IPEND: the CLI (default build/src/ipend)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ipend="${1:-$root/build/src/ipend}"
[ -x "$ipend" ] || { echo "swingup_cases.sh: no ipend CLI at $ipend" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
models="$root/examples/models"
echo "| case | multi-start J (winning start, converged starts) | wall time [s] | replay: peak \|u\|, peak \|x\| [m], final error | --single-start J (wall time [s]) |"
echo "|---|---|---:|---|---|"
while IFS='|' read -r label model args u_max; do
  plan="$tmp/plan.csv"
  start=$(date +%s.%N)
  if "$ipend" swingup "$models/$model" $args -o "$plan" 2> "$tmp/err"; then
    wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
    j=$(sed -n 's/.*: cost \([^,]*\),.*/\1/p' "$tmp/err" | head -1)
    winner=$(sed -n 's/^ipend swingup: start [0-9]* (\(.*\)): .*(the plan)$/\1/p' "$tmp/err")
    conv=$(grep -c ": converged," "$tmp/err" || true)
    total=$(grep -c "^ipend swingup: start " "$tmp/err" || true)
    "$ipend" simulate "$models/$model" --controller "$plan" --u-max "$u_max" -o "$tmp/run.csv" 2> "$tmp/sim"
    replay=$(sed -n 's/.*peak |u| \([^,]*\), peak |x| \([^ ]*\) m, final-state error \([^ ]*\) .*/\1, \2, \3/p' "$tmp/sim")
    result="$j ($winner, $conv of $total) | $wall | $replay"
  else
    wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
    best=$(sed -n 's/.*best final-state error \([^ ]*\) .*/\1/p' "$tmp/err")
    result="refused: best final-state error $best | $wall | —"
  fi
  start=$(date +%s.%N)
  if "$ipend" swingup "$models/$model" $args --single-start -o "$plan" 2> "$tmp/err"; then
    single="$(sed -n 's/.*: cost \([^,]*\),.*/\1/p' "$tmp/err" | head -1)"
  else
    single="refused"
  fi
  single="$single ($(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'))"
  echo "| $label | $result | $single |"
done <<'EOF'
single (quanser_ip02, 3 s, 8.6 N, 0.35 m)|quanser_ip02.json|--t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35|8.6
double (bogdanov, 3 s, 60 N, 1 m)|bogdanov.json|--t-final 3 --sample-time 0.02 --u-max 60 --x-max 1|60
triple (triple_ilmenau, 3 s, 40 m/s², 0.8 m)|triple_ilmenau.json|--t-final 3 --sample-time 0.01 --u-max 40 --x-max 0.8|40
triple, track 0.6 m|triple_ilmenau.json|--t-final 3 --sample-time 0.01 --u-max 40 --x-max 0.6|40
single at 7 N|quanser_ip02.json|--t-final 3 --sample-time 0.02 --u-max 7 --x-max 0.35|7
single in 2.5 s|quanser_ip02.json|--t-final 2.5 --sample-time 0.02 --u-max 8.6 --x-max 0.35|8.6
EOF
