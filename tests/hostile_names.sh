#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Hostile output names through every subcommand that writes a file: usage `hostile_names.sh IPEND
# SOURCE_DIR`. Each name is a file name a script or a careless shell could hand over: newlines and
# tabs, quotes, $(...), backticks, ;, |, a leading '-', names ending .partial or .tmp, and inputs
# named like the output's scratch file. For each command x name, in a fresh folder, it asserts:
# - nothing ran: no file PWNED appears anywhere (every name tries to create one);
# - the inputs are byte for byte what they were;
# - exit 0 leaves exactly the inputs plus the output under the given name, non-empty;
#   exit 2 leaves exactly the inputs, and stderr is one line "ipend: ...";
# - a name with a control character is refused (exit 2), every other name is written;
# - no scratch file is left in the folder or in TMPDIR.
# Closes with "N passed, N failed". A third argument `sample` runs 5 of the 14 names (the
# injection, $(...), a .partial name, an input's name, spaces): the sanitizer build's run, where
# each instrumented command costs ~0.5 s.
set -uo pipefail
ipend=$1
src=$2
sample=${3:-}
models=$src/examples/models
work=$(mktemp -d "${TMPDIR:-/tmp}/ipend-hostile.XXXXXX")
trap 'rm -rf "$work"' EXIT
mkdir "$work/tmp"  # the commands' TMPDIR: gnuplot's script and log go there, and must not stay

# Inputs made once: a short run of the single pendulum and a swing-up plan of it.
"$ipend" simulate "$models/single.json" --t-end 0.5 --dt 0.05 --pulse 0.5,0,0.1 -q -o "$work/run.csv" ||
  { echo "setup: simulate failed"; exit 1; }
"$ipend" swingup "$models/single.json" --t-final 2 --sample-time 0.05 --u-max 20 --x-max 1 --hold 0.2 \
  -q -o "$work/plan.csv" || { echo "setup: swingup failed"; exit 1; }

names=(
  $'x\nsystem "touch PWNED"\n.gif'
  $'tab\there.out'
  $'esc\e[2J.out'
  "it's \"quoted\".out"
  '$(touch PWNED).out'
  '`touch PWNED`.out'
  'a;touch PWNED;b.out'
  'a|touch PWNED.out'
  '-leading.out'
  'ends.partial'
  'ends.tmp'
  'plan.csv'
  ' spaced name .out'
  'ünïcödé.out'
)
if [ "$sample" = sample ]; then
  names=("${names[0]}" "${names[4]}" "${names[9]}" "${names[11]}" "${names[12]}")
elif [ -n "$sample" ]; then
  echo "hostile_names.sh: unknown third argument '$sample' (expected: sample)" >&2
  exit 2
fi
# Each command writes its output with --output=NAME (so a leading '-' stays a value).
commands=(
  "simulate|MODEL --t-end 0.2 -q"
  "simulate-plan|MODEL --controller plan.csv.partial --u-max 20 -q"
  "swingup|MODEL --t-final 2 --sample-time 0.05 --u-max 20 --x-max 1 --hold 0.2 -q"
  "animate|run.csv --model MODEL --fps 10"
  "plot|run.csv"
  "equations|MODEL --format c"
  "export-mjcf|MODEL"
  "export-controller|MODEL --lqr --measure x,theta1 --quantize 50000,4096 --estimator ekf --process-noise 1e-10,1e-10,1e-6,1e-4"
)

passed=0
failed=0
check() {  # label, condition (0 = ok), detail
  if [ "$2" -eq 0 ]; then passed=$((passed + 1)); else
    failed=$((failed + 1))
    echo "FAILED: $1: $3"
  fi
}
listing() { (cd "$1" && find . -mindepth 1 -print0 | LC_ALL=C sort -z | tr '\0' '\n'); }

for entry in "${commands[@]}"; do
  command=${entry%%|*}
  args=${entry#*|}
  sub=$command
  [ "$command" = simulate-plan ] && sub=simulate
  for name in "${names[@]}"; do
    label="$command -o $(printf '%q' "$name")"
    dir=$work/case
    rm -rf "$dir" && mkdir "$dir"
    cp "$models/single.json" "$dir/model.json"
    cp "$work/run.csv" "$dir/run.csv"
    # The plan sits under the name of the scratch file an output "plan.csv" once got.
    cp "$work/plan.csv" "$dir/plan.csv.partial"
    before=$(cd "$dir" && sha256sum model.json run.csv plan.csv.partial)
    inputs=$(listing "$dir")
    read -r -a argv <<<"${args//MODEL/model.json}"
    (cd "$dir" && TMPDIR=$work/tmp "$ipend" "$sub" "${argv[@]}" "--output=$name" >"$work/stdout" 2>"$work/stderr")
    code=$?
    after=$(cd "$dir" && sha256sum model.json run.csv plan.csv.partial 2>&1)
    check "$label: no command ran" "$(find "$work" -name PWNED | grep -c .)" "a file PWNED appeared"
    [ "$before" = "$after" ]
    check "$label: inputs unchanged" $? "$after"
    control=0
    [[ "$name" == *[[:cntrl:]]* ]] && control=1
    if [ "$control" -eq 1 ]; then
      [ "$code" -eq 2 ]
      check "$label: refused" $? "exit code $code"
    else
      [ "$code" -eq 0 ]
      check "$label: written" $? "exit code $code: $(head -c 300 "$work/stderr")"
    fi
    [ -z "$(listing "$work/tmp")" ]
    check "$label: no scratch file left in TMPDIR" $? "$(listing "$work/tmp")"
    if [ "$code" -eq 0 ]; then
      [ -s "$dir/$name" ]
      check "$label: the output has the given name" $? "$(listing "$dir")"
      expected=$(printf '%s\n%s' "$inputs" "./$name" | LC_ALL=C sort)
      [ "$(listing "$dir" | LC_ALL=C sort)" = "$expected" ]
      check "$label: no stray file" $? "$(listing "$dir")"
    else
      [ "$code" -eq 2 ] && [ "$(wc -l <"$work/stderr")" -eq 1 ] && grep -q '^ipend: ' "$work/stderr"
      check "$label: one error line, exit 2" $? "exit $code: $(head -c 300 "$work/stderr")"
      [ "$(listing "$dir")" = "$inputs" ]
      check "$label: no stray file" $? "$(listing "$dir")"
    fi
  done
done
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
