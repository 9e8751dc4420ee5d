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
# Each case starts from a copy of this folder (the plan under the name of the scratch file an
# output "plan.csv" once got).
mkdir "$work/inputs"
cp "$models/single.json" "$work/inputs/model.json"
cp "$work/run.csv" "$work/inputs/run.csv"
cp "$work/plan.csv" "$work/inputs/plan.csv.partial"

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
check() {  # label, condition (0 = ok), then the command that prints the detail of a failure
  if [ "$2" -eq 0 ]; then passed=$((passed + 1)); else
    failed=$((failed + 1))
    echo "FAILED: $1: $("${@:3}")"
  fi
}
# The listings, the PWNED search and the error-line check run in this shell, not as find | sort
# or grep: 112 cases of ~10 checks each spent most of this script's 18 s starting processes.
# `**` walks subfolders too; LC_COLLATE=C sorts the names bytewise, as `LC_ALL=C sort` did.
shopt -s globstar dotglob nullglob
LC_COLLATE=C
list_into() {  # array name, folder: its entries as "./path", sorted
  local -n into=$1
  local entry
  into=()
  for entry in "$2"/**; do [ "$entry" = "$2/" ] || into+=("./${entry#"$2"/}"); done  # not $2/ itself
}
show_listing() { local shown; list_into shown "$1"; printf '%s\n' "${shown[@]}"; }
show_stderr() { echo "exit code $code: $(head -c 300 "$work/stderr")"; }
same_entries() {  # array name, array name: the same entries
  local -n one=$1 two=$2
  [ "${#one[@]}" -eq "${#two[@]}" ] && [ "${one[*]}" = "${two[*]}" ]
}
# Every case starts from a copy of $work/inputs: the inputs are unchanged if their checksums are
# these.
before=$(cd "$work/inputs" && sha256sum model.json run.csv plan.csv.partial)

for entry in "${commands[@]}"; do
  command=${entry%%|*}
  args=${entry#*|}
  sub=$command
  [ "$command" = simulate-plan ] && sub=simulate
  for name in "${names[@]}"; do
    label="$command -o $(printf '%q' "$name")"
    dir=$work/case
    rm -rf "$dir" && cp -r "$work/inputs" "$dir"
    list_into inputs "$dir"
    read -r -a argv <<<"${args//MODEL/model.json}"
    cd "$dir" || exit 1
    TMPDIR=$work/tmp "$ipend" "$sub" "${argv[@]}" "--output=$name" >"$work/stdout" 2>"$work/stderr"
    code=$?
    after=$(sha256sum model.json run.csv plan.csv.partial 2>&1)
    cd "$work" || exit 1
    hits=("$work"/**/PWNED)
    check "$label: no command ran" "${#hits[@]}" echo "a file PWNED appeared: ${hits[*]}"
    [ "$before" = "$after" ]
    check "$label: inputs unchanged" $? echo "$after"
    if [[ "$name" == *[[:cntrl:]]* ]]; then
      [ "$code" -eq 2 ]
      check "$label: refused" $? echo "exit code $code"
    else
      [ "$code" -eq 0 ]
      check "$label: written" $? show_stderr
    fi
    list_into scratch "$work/tmp"
    [ "${#scratch[@]}" -eq 0 ]
    check "$label: no scratch file left in TMPDIR" $? show_listing "$work/tmp"
    list_into outputs "$dir"
    if [ "$code" -eq 0 ]; then
      [ -s "$dir/$name" ]
      check "$label: the output has the given name" $? show_listing "$dir"
      # Exactly the inputs and the output: one entry more than the inputs, all of them there.
      declare -A present=()
      for e in "${outputs[@]}"; do present[$e]=1; done
      ok=0
      [ "${#outputs[@]}" -eq $((${#inputs[@]} + 1)) ] && [ -n "${present[./$name]:-}" ] || ok=1
      for e in "${inputs[@]}"; do [ -n "${present[$e]:-}" ] || ok=1; done
      unset present
      check "$label: no stray file" $ok show_listing "$dir"
    else
      mapfile -t err_lines <"$work/stderr"
      [ "$code" -eq 2 ] && [ "${#err_lines[@]}" -eq 1 ] && [[ ${err_lines[0]} == "ipend: "* ]]
      check "$label: one error line, exit 2" $? show_stderr
      same_entries outputs inputs
      check "$label: no stray file" $? show_listing "$dir"
    fi
  done
done
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
