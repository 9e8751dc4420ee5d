#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# `ipend equations` output run by the external tools: latex compiles with pdflatex,
# octave runs in Octave and agrees with `ipend eval` to 1e-12. Usage: equations_tools.sh IPEND
# SOURCE_DIR latex|octave. Exit 77 (CTest SKIP_RETURN_CODE) when the tool is not installed.
set -euo pipefail
ipend=$1 src=$2 what=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
models=("$src"/examples/models/*.json)
# Besides the examples, in both checks: Coulomb friction (tanh terms) on the cart and the joints.
echo '{"coulomb_velocity": 0.05, "cart": {"mass": 1.2, "damping": 0.1, "coulomb": 0.9},
  "links": [{"mass": 0.3, "length": 0.4, "damping": 0.02, "coulomb": 0.03},
            {"mass": 0.2, "length": 0.3, "coulomb": 0.01}]}' >"$dir/coulomb2.json"
models+=("$dir/coulomb2.json")
case "$what" in
  latex)
    command -v pdflatex >/dev/null || { echo "pdflatex not installed: skipped"; exit 77; }
    for m in "${models[@]}"; do
      for mode in "" --symbolic; do
        b=$(basename "$m" .json)${mode:+_symbolic}
        "$ipend" equations "$m" --format latex --standalone $mode -o "$dir/$b.tex"
        (cd "$dir" && pdflatex -interaction=nonstopmode -halt-on-error "$b.tex" >"$b.out" 2>&1) ||
          { tail -20 "$dir/$b.out"; echo "FAIL: $b.tex does not compile"; exit 1; }
        echo "ok: $b.tex"
      done
    done
    # The fragment inside a document of the user's.
    "$ipend" equations "$src/examples/models/double_cylinder.json" --format latex --symbolic \
      -o "$dir/fragment.tex"
    printf '%s\n' '\documentclass{article}' '\usepackage{amsmath}' '\begin{document}' \
      '\input{fragment}' '\end{document}' >"$dir/wrap.tex"
    (cd "$dir" && pdflatex -interaction=nonstopmode -halt-on-error wrap.tex >wrap.out 2>&1) ||
      { tail -20 "$dir/wrap.out"; echo "FAIL: the fragment does not compile"; exit 1; }
    echo "ok: fragment"
    ;;
  octave)
    command -v octave-cli >/dev/null || { echo "octave not installed: skipped"; exit 77; }
    # Besides the examples: relative angles (expanded, and factored above n = 4), the other
    # frames, absolute friction, the simplified model and the acceleration input.
    link='{"mass": 0.3, "length": 0.4, "damping": 0.02}'
    w='"weight": {"shape": "ring", "mass": 0.1, "inner_radius": 0.02, "outer_radius": 0.04}'
    echo "{\"frame\": {\"reference\": \"right\", \"direction\": \"ccw\"}, \"angles\": \"relative\",
      \"input\": \"acceleration\", \"cart\": {\"mass\": 1, \"damping\": 0.2},
      \"links\": [$link, $link, {\"mass\": 0.2, \"length\": 0.3, $w}]}" >"$dir/rel3.json"
    echo "{\"frame\": {\"reference\": \"left\", \"direction\": \"cw\"}, \"angles\": \"relative\",
      \"friction\": \"absolute\", \"cart\": {\"mass\": 1, \"damping\": 0.2},
      \"links\": [$link, $link, $link, $link, $link, $link]}" >"$dir/rel6.json"
    echo "{\"frame\": {\"reference\": \"bottom\", \"direction\": \"ccw\"}, \"angles\": \"relative\",
      \"simplified\": true, \"cart\": {\"mass\": 1},
      \"links\": [$link, $link, $link, $link, $link]}" >"$dir/rel5s.json"
    models+=("$dir/rel3.json" "$dir/rel6.json" "$dir/rel5s.json")
    for m in "${models[@]}"; do
      n=$(grep -o '"length"' "$m" | wc -l)
      q=0.3 v=0.7
      for ((i = 1; i <= n; i++)); do
        q+=",$(awk "BEGIN {print 0.4 * $i - 1.1}")" v+=",$(awk "BEGIN {print 1.3 - 0.5 * $i}")"
      done
      "$ipend" eval "$m" --q "$q" --v "$v" --force 0.9 >"$dir/expected.json"
      for mode in "" --symbolic; do
        "$ipend" equations "$m" --format octave $mode --name eqf -o "$dir/eqf.m"
        cat >"$dir/check.m" <<OCT
e = jsondecode(fileread('expected.json'));
[M, h, qdd] = eqf([$q]', [$v]', 0.9);
rel = @(a, b) max(abs(a(:) - b(:))) / max(abs(b(:)));
err = max([rel(M, e.M), rel(h, e.h(:)), rel(qdd, e.qdd(:))]);
printf('%s %s: worst relative error %g\n', '$(basename "$m")', '$mode', err);
if !(err <= 1e-12), exit(1); end
OCT
        (cd "$dir" && octave-cli --no-window-system --quiet check.m) || { echo "FAIL: $m $mode"; exit 1; }
      done
    done
    # --symbolic's defaults from outside the file: p = eqf() is the model file's values, and a
    # partial struct is completed from them: p.m0 = 2.5 alone gives ipend eval's numbers of the
    # same file with the cart's mass 2.5 (and the gravity 9.81 the file has: p.g = 9.81).
    "$ipend" equations "$src/examples/models/double.json" --format octave --symbolic --name eqf \
      -o "$dir/eqf.m"
    sed 's/"cart": {"mass": 1.5,/"cart": {"mass": 2.5,/' "$src/examples/models/double.json" \
      >"$dir/double_m0.json"
    grep -q '"mass": 2.5' "$dir/double_m0.json" || { echo "FAIL: double.json's cart mass not found"; exit 1; }
    "$ipend" eval "$dir/double_m0.json" --q 0.3,-0.7,0.4 --v 0.7,0.8,0.3 --force 0.9 >"$dir/expected.json"
    cat >"$dir/check.m" <<'OCT'
p = eqf();
if !(isstruct(p) && p.m0 == 1.5 && p.m1 == 0.5 && p.L2 == 0.75 && p.g == 9.81), exit(1); end
e = jsondecode(fileread('expected.json'));
[M, h, qdd] = eqf([0.3, -0.7, 0.4]', [0.7, 0.8, 0.3]', 0.9, struct('m0', 2.5));
rel = @(a, b) max(abs(a(:) - b(:))) / max(abs(b(:)));
err = max([rel(M, e.M), rel(h, e.h(:)), rel(qdd, e.qdd(:))]);
printf('partial struct p.m0 = 2.5: worst relative error %g\n', err);
if !(err <= 1e-12), exit(1); end
msg = 'no error';
try
  eqf([0.3, -0.7, 0.4]', [0.7, 0.8, 0.3]', 0.9, struct('mass', 2.5));
catch failure
  msg = failure.message;
end
if isempty(strfind(msg, 'eqf: p.mass is not a parameter of this model')), disp(msg); exit(1); end
disp('ok: p = eqf() and a partial struct');
OCT
    (cd "$dir" && octave-cli --no-window-system --quiet check.m) || { echo "FAIL: --symbolic defaults"; exit 1; }
    ;;
  *) echo "unknown check $what"; exit 2 ;;
esac
