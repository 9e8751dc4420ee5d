#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# docs/IDENTIFY.md's worked example, end to end: three 20 s runs of the "rig" (rig_truth.json)
# at 1 kHz under sums of sines, reduced to what encoders give (t, x, theta1, theta2 and the force;
# x quantized to 10 um, the angles to 2 pi / 16384), then `ipend identify` from the "CAD" model
# (rig_cad.json) on two runs, validated on the third; prints the table of the docs and fails
# when a fitted field is more than 3 standard errors from the truth (CTest identify_worked_example).
#
#   examples/identify/run.sh [IPEND] [OUT]   IPEND: the CLI (default build/src/ipend),
#                                            OUT: the folder for the runs and results (default results/identify)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
ipend="${1:-$root/build/src/ipend}"
out="${2:-$root/results/identify}"
[ -x "$ipend" ] || { echo "run.sh: no ipend CLI at $ipend (build it, or give its path)" >&2; exit 2; }
mkdir -p "$out"
# Run k: a different start angle and set of sines.
sines=("--sine 3,0.2 --sine 1.5,0.43 --sine 1,0.77 --sine 0.75,1.43"
       "--sine 2.5,0.27 --sine 1.5,0.5 --sine 1,0.9 --sine 0.6,1.7"
       "--sine 3,0.23 --sine 1.2,0.61 --sine 0.8,1.1 --sine 0.6,2.1")
q0=("0,-0.6,0" "0,-0.3,0" "0,0.2,0.1")
for k in 1 2 3; do
  # shellcheck disable=SC2086  # the sines are separate options
  "$ipend" simulate "$here/rig_truth.json" --t-end 20 --dt 0.001 --rtol 1e-10 --atol 1e-10 \
    --q0 "${q0[k - 1]}" ${sines[k - 1]} -o "$out/full$k.csv"
  awk -F, 'function q(v, s) { return s * (v >= 0 ? int(v / s + 0.5) : -int(-v / s + 0.5)) }
    NR == 1 { print "t,x,theta1,theta2,force"; next }
    { printf "%s,%.17g,%.17g,%.17g,%s\n", $1, q($2, 1e-5), q($3, 6.283185307179586 / 16384),
      q($4, 6.283185307179586 / 16384), $8 }' "$out/full$k.csv" >"$out/run$k.csv"
done
"$ipend" identify "$here/rig_cad.json" "$out/run1.csv" "$out/run2.csv" --validate "$out/run3.csv" \
  --fit cart.damping,cart.coulomb,links.*.inertia,links.*.damping,links.*.coulomb \
  -o "$out/rig_fitted.json" --report "$out/report.json" --plot "$out/fit.png"
# The first step alone, for comparison.
"$ipend" identify "$here/rig_cad.json" "$out/run1.csv" "$out/run2.csv" --validate "$out/run3.csv" \
  --fit cart.damping,cart.coulomb,links.*.inertia,links.*.damping,links.*.coulomb \
  --equation-error-only -q -o "$out/rig_fitted_ee.json" --report "$out/report_ee.json"
python3 - "$out/report.json" "$here/rig_truth.json" "$out/report_ee.json" <<'PY'
import json, sys
report, truth, first = (json.load(open(a)) for a in sys.argv[1:4])
def true_value(path):
    node = truth
    for part in path.split("."):
        node = node[int(part) - 1] if part.isdigit() else node[part]
    return node
print("| field | truth | start | equation error | fitted | ± standard error | off by |")
print("|---|---|---|---|---|---|---|")
for f in report["fields"]:
    t = true_value(f["field"])
    print(f"| {f['field']} | {t:g} | {f['start']:g} | {f['equation_error_value']:.4g} | {f['value']:.5g} "
          f"| {f['standard_error']:.2g} | {(f['value'] - t) / f['standard_error']:+.2f} SE |")
for name, r in (("fitted", report), ("equation error alone", first)):
    v = r["validation_runs"][0]["output_rms"]
    print(f"validation output RMS, {name}: x {v['x'] * 1e3:.3g} mm, theta1 {v['theta1'] * 1e3:.3g} mrad, "
          f"theta2 {v['theta2'] * 1e3:.3g} mrad")
print(f"iterations {report['iterations']} + {report['output_error_iterations']}, {report['seconds']:.2f} s")
far = [f["field"] for f in report["fields"] if abs(f["value"] - true_value(f["field"])) > 3 * f["standard_error"]]
if far:
    sys.exit(f"run.sh: fitted more than 3 standard errors from the truth: {', '.join(far)}")
PY
