#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# docs/ESTIMATION.md's example: the single pendulum's swing-up plan (Quanser IP02 model, +-8.6 N,
# |x| <= 0.35 m) replayed twice by `ipend simulate`: with the exact state, and on a rig that
# measures only x and theta1 with encoders (0.02 mm: 50 000 counts per metre; 4096 counts per
# revolution), applies each input one sample late, and feeds the plan's feedback the EKF's
# estimate. Prints the final errors of both and fails unless both end upright (|theta1| < 0.02
# rad, wrapped) and at rest (and, with IPEND_CHECK_DOC=FILE, unless FILE quotes both lines); plots theta1 and its rate, true and estimated (gnuplot, if there).
#
#   examples/output_feedback/run.sh [IPEND] [OUT]   IPEND: the CLI (default build/src/ipend),
#                                                   OUT: the folder of the results (default results/output_feedback)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
ipend="${1:-$root/build/src/ipend}"
out="${2:-$root/results/output_feedback}"
[ -x "$ipend" ] || { echo "run.sh: no ipend CLI at $ipend (build it, or give its path)" >&2; exit 2; }
mkdir -p "$out"
model="$root/examples/models/quanser_ip02.json"
"$ipend" swingup "$model" --t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35 -q -o "$out/plan.csv"
"$ipend" simulate "$model" --controller "$out/plan.csv" --u-max 8.6 --dt 0.02 -q -o "$out/exact.csv"
"$ipend" simulate "$model" --controller "$out/plan.csv" --u-max 8.6 --dt 0.02 --measure x,theta1 \
  --quantize 50000,4096 --delay 1 --estimator ekf --process-noise 1e-10,1e-10,1e-5,1e-3 -q \
  -o "$out/encoders.csv"
python3 - "$out/exact.csv" "$out/encoders.csv" "${IPEND_CHECK_DOC:-}" <<'PY'
import csv, math, sys
def final(path):
    rows = list(csv.DictReader(open(path)))
    end = rows[-1]
    theta = math.remainder(float(end["theta1"]), 2 * math.pi)
    errors = {"x": abs(float(end["x"])), "theta1": abs(theta), "x_dot": abs(float(end["x_dot"])),
              "theta1_dot": abs(float(end["theta1_dot"]))}
    worst = max(abs(float(r["theta1_hat"]) - float(r["theta1"])) for r in rows[10:]) if "theta1_hat" in end else None
    return errors, worst
ok = True
doc = open(sys.argv[3], encoding="utf-8").read() if len(sys.argv) > 3 and sys.argv[3] else None
for label, path in (("exact state", sys.argv[1]), ("x, theta1 encoders + EKF, 1 sample late", sys.argv[2])):
    errors, worst = final(path)
    line = ", ".join(f"|{k}| {v:.2e}" for k, v in errors.items())
    text = f"{label}: final {line}" + (f"; worst |theta1_hat - theta1| {worst:.2e} rad" if worst is not None else "")
    print(text)
    ok = ok and errors["theta1"] < 0.02 and errors["x_dot"] < 0.1 and errors["theta1_dot"] < 0.1
    # IPEND_CHECK_DOC=docs/ESTIMATION.md (the CTest): the docs quote this line as printed.
    if doc is not None and text not in doc:
        print(f"run.sh: {sys.argv[3]} does not quote this line as printed", file=sys.stderr)
        ok = False
sys.exit(0 if ok else 1)
PY
if command -v gnuplot >/dev/null; then
  gnuplot <<GP
set terminal pngcairo size 1000,700 noenhanced
set output "$out/output_feedback.png"
set datafile separator ","
set key autotitle columnhead
set multiplot layout 2,1 title "Swing-up plan replayed: exact state vs x, theta1 encoders + EKF (1 sample late)"
set ylabel "theta1 [rad]"
plot "$out/exact.csv" using "t":"theta1" with lines title "exact state", \
     "$out/encoders.csv" using "t":"theta1" with lines title "encoders + EKF: true", \
     "$out/encoders.csv" using "t":"theta1_hat" with lines dashtype 2 title "EKF estimate"
set ylabel "theta1_dot [rad/s]"
set xlabel "t [s]"
plot "$out/exact.csv" using "t":"theta1_dot" with lines title "exact state", \
     "$out/encoders.csv" using "t":"theta1_dot" with lines title "encoders + EKF: true", \
     "$out/encoders.csv" using "t":"theta1_dot_hat" with lines dashtype 2 title "EKF estimate"
unset multiplot
GP
  echo "plot: $out/output_feedback.png"
fi
