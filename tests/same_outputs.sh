#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Checks that a change moves no number: builds the `ipend` CLI of BASE_COMMIT and of the working
# tree, runs the same fixed list of commands with both (eval, simulate with every stepper, inputs
# and closed loops, linearize, lqr, equilibria, swingup, equations in every format, export-mjcf,
# a few animate/plot, on every example model and on frame/angle/friction variants of them) and
# compares standard output, the files written, the exit code and standard error byte for byte
# (wall times masked, see normalize_stderr). Prints one line per command, `same: …` or
# `DIFFERENT: …` with the first differing line, then `N passed, N failed`; exits 1 on any
# difference.
#
#   tests/same_outputs.sh BASE_COMMIT [BUILD_DIR_FOR_HEAD]
#   tests/same_outputs.sh --list            # print the command list, build nothing
#
# BASE_COMMIT is exported with `git archive` into BUILD_DIR_FOR_HEAD-base-<commit> and built there
# (g++, Release -O2 -DNDEBUG as tests/run.sh, the CLI only; kept for the next check). The working tree's CLI is built in
# BUILD_DIR_FOR_HEAD (default build-same-outputs/, kept, so later runs rebuild incrementally; a
# folder without a CMake cache is configured with the base's flags). Builds use -j2. README.md,
# "Checking that a change moves no number", says when to run it and what it cannot see.
set -euo pipefail
usage() { echo "usage: tests/same_outputs.sh BASE_COMMIT [BUILD_DIR_FOR_HEAD] | --list" >&2; exit 2; }
if [ $# -lt 1 ] || [ $# -gt 2 ]; then usage; fi
list_only=0
if [ "$1" = --list ]; then
  [ $# -eq 1 ] || usage
  list_only=1
fi
head_build=${2:-}
case $head_build in /* | "") ;; *) head_build=$PWD/$head_build ;; esac  # relative to the caller
cd "$(dirname "$0")/.."
root=$PWD

# ---------------------------------------------------------------------------------------------
# The command list. Each entry is a shell snippet run in a fresh folder holding m/ (the working
# tree's examples/models/*.json) and v/ (variants made from them below); `ipend` is the CLI under
# test. An entry may chain commands (a plan, then its replay): its files are compared together.

cmds=()
add() { cmds+=("$*"); }

# n + 1 comma-separated numbers: the first value, then the first n of the list.
numbers() {  # n first v1 v2 ...
  local n=$1 out=$2 i
  shift 2
  local list=("$@")
  for ((i = 0; i < n; i++)); do out+=",${list[i % ${#list[@]}]}"; done
  echo "$out"
}
links_of() { grep -o '"length"' "$1" | wc -l; }  # weights have no "length"

angles=(0.3 -0.2 0.25 -0.15 0.1 -0.05 0.2 -0.25 0.15 -0.1)
rates=(-0.5 0.4 -0.3 0.6 -0.2 0.1 -0.4 0.3 -0.6 0.5)
tilts=(0.05 -0.03 0.02 -0.04 0.01 -0.02 0.03 -0.01 0.04 -0.05)

# The example models: every command on each. Cheap options throughout: the whole list takes
# 10 to 25 s per CLI on the shared 2-core machine (chain10's 1024 equilibria, 0.9 MB of JSON,
# are the largest output).
for path in "$root"/examples/models/*.json; do
  name=$(basename "$path")
  m=m/$name
  n=$(links_of "$path")
  q=$(numbers "$n" 0.1 "${angles[@]}")
  v=$(numbers "$n" 0.2 "${rates[@]}")
  q0=$(numbers "$n" 0 "${tilts[@]}")
  weights="$(numbers "$n" 10 100),$(numbers "$n" 1 1)"  # x 10, angles 100, velocities 1
  umax=20
  case $name in
    chain10.json) umax=5 ;;           # the dLQR gains reach 1e6: unbounded, the run crawls
    triple_ilmenau.json) umax=30 ;;  # a cart acceleration [m/s^2]
  esac
  add "ipend eval $m --q $q --v $v --u 1.5 --derivatives"
  add "ipend eval - --q downward --fields qdd,kinetic,potential,dqdd_du --pretty < $m"
  add "ipend simulate $m --t-end 5 --pulse 0.2,0,0.1 -q"
  add "ipend simulate $m --t-end 3 --q0 $q0 --v0 $v --stepper rk4 --h 1e-3 --sine 0.5,1 --report -o run.csv"
  add "ipend simulate $m --t-end 3 --q0 $q0 --stepper bulirsch_stoer --rtol 1e-10 --atol 1e-12" \
      "--step 0.3,0.5 --pulse -0.2,1,1.5 --dt 0.02 --report -o run.csv"
  add "ipend simulate $m --t-end 2 --at upright --q0 $q0 --lqr --u-max $umax -o run.csv"
  add "ipend linearize $m"
  add "ipend linearize $m --at downward --sample-time 0.01 --measure 0,1 --pretty"
  add "ipend linearize $m --at $q --v $v --u 0.5 --sample-time 0.02 --discretization rk4"
  add "ipend lqr $m --q-diag $weights --r 0.1"
  add "ipend lqr $m --at downward --sample-time 0.01"
  add "ipend equilibria $m"
  for format in text latex octave c python; do
    add "ipend equations $m --format $format"
    add "ipend equations $m --format $format --symbolic"
  done
  add "ipend equations $m --format latex --standalone --symbolic -o eq.tex &&" \
      "ipend equations $m --format c --name cart_dynamics -o eq.h"
  add "ipend export-mjcf $m"
done

# Variants: the frames, angle and friction conventions and model kinds the examples leave out.
variants() {  # writes the variant models into folder $1
  local d=$1 m=$root/examples/models
  sed 's/"reference": "top", "direction": "cw"/"reference": "bottom", "direction": "ccw"/' \
    "$m/double_sphere.json" >"$d/double_sphere_bottom_ccw.json"
  sed 's/"reference": "top", "direction": "cw"/"reference": "left", "direction": "cw"/' \
    "$m/double.json" >"$d/double_left_cw.json"
  sed 's/"reference": "top", "direction": "ccw"/"reference": "right", "direction": "ccw"/' \
    "$m/quanser_ip02.json" >"$d/quanser_right_ccw.json"
  sed 's/"frame":/"angles": "relative", "frame":/' "$m/double_ring.json" >"$d/double_ring_relative.json"
  sed 's/"friction": "relative"/"friction": "absolute", "angles": "relative"/' \
    "$m/triple_ilmenau.json" >"$d/triple_relative_absolute_friction.json"
  sed 's/"frame":/"simplified": true, "frame":/' "$m/single.json" >"$d/single_simplified.json"
  sed 's/"frame":/"angles": "relative", "frame":/' "$m/chain10.json" >"$d/chain10_relative.json"
}
for spec in double_sphere_bottom_ccw:2 double_left_cw:2 quanser_right_ccw:1 double_ring_relative:2 \
            triple_relative_absolute_friction:3 single_simplified:1 chain10_relative:10; do
  m=v/${spec%:*}.json
  n=${spec#*:}
  q=$(numbers "$n" 0.1 "${angles[@]}")
  v=$(numbers "$n" 0.2 "${rates[@]}")
  add "ipend eval $m --q $q --v $v --u -0.7 --derivatives"
  add "ipend simulate $m --t-end 5 --q0 downward --v0 $v --pulse 0.2,0,0.1 --report -q"
  add "ipend linearize $m --at downward --sample-time 0.01 --discretization euler"
  add "ipend equilibria $m"
  [ "$n" -lt 10 ] && add "ipend lqr $m --sample-time 0.02"
  add "ipend equations $m --format text --symbolic"
  add "ipend equations $m --format octave"
done

# Swing-up plans (docs/SWINGUP.md's three examples and two more), each replayed closed loop
# (--controller) and open loop (--u-table).
add "ipend swingup m/quanser_ip02.json --t-final 3 --sample-time 0.02 --u-max 8.6 --x-max 0.35 -o plan.csv &&" \
    "ipend simulate m/quanser_ip02.json --controller plan.csv --u-max 8.6 -o run.csv &&" \
    "ipend simulate m/quanser_ip02.json --u-table plan.csv --t-end 1 -o open.csv"
add "ipend swingup m/bogdanov.json --t-final 3 --sample-time 0.02 --u-max 60 --x-max 1 -o plan.csv &&" \
    "ipend simulate m/bogdanov.json --controller plan.csv --u-max 60 --q0 0,3.12,3.16 --t-end 5 -o run.csv"
add "ipend swingup m/triple_ilmenau.json --t-final 3 --sample-time 0.01 --u-max 40 --x-max 0.8 -o plan.csv &&" \
    "ipend simulate m/triple_ilmenau.json --controller plan.csv --u-max 40 --dt 0.005 -o run.csv"
add "ipend swingup m/double.json --t-final 3 --sample-time 0.02 --u-max 60 --x-max 1 --to up-down -o plan.csv &&" \
    "ipend simulate m/double.json --controller plan.csv --u-max 60 -q -o run.csv"
add "ipend swingup m/single.json --t-final 2 --sample-time 0.02 --u-max 5 --x-max 0.5 --hold 1 --margin 0.2 -q"
add "ipend swingup m/cartpole_gymnasium.json --t-final 2 --sample-time 0.02 --u-max 10 --x-max 2.4" \
    "--max-iterations 30 -o plan.csv"  # stops early: the error path, with its numbers

# More inputs and closed loops on the paper's double pendulum, and error paths with numbers.
add "ipend eval m/double.json --states - --derivatives <<< '[{\"q\": [0, 0.1, 0.2], \"v\": [0, 1, -1], \"force\": 2}, {\"q\": [0.3, 3, -3]}]'"
add "ipend simulate m/double_sphere.json --t-end 30 --pulse 0.2,0,0.1 --rtol 1e-10 --atol 1e-12 -q -o fig6.csv"
add "ipend simulate m/bogdanov.json --t-end 30 --q0 0,0.3,-0.2 -q -o long.csv --report --stepper dopri5 --rtol 1e-12 --atol 1e-12"
add "ipend simulate m/double.json --lqr --at downward --q0 0,2.8,-2.9 --q-diag 1,10,10,1,1,1 --r 2 --sample-time 0.005 --t-end 5"
add "ipend simulate m/double.json --lqr --at up-down --q0 0,0.05,3.1 --t-end 3 -q"
add "ipend simulate m/single.json --t-end 5 --pulse 2,0,0.5 --rail 0.3"
add "ipend simulate m/single.json --t-end 1 --pulse 2,1.5,2 --dt 0.3"
add "ipend simulate m/double.json --t-end 2 --pulse 0.2,0,0.1 --pulse 0.1,0.5,0.7 --sine 0.05,2 --step -0.1,1 --dt 0.05 --stepper rk4 --h 2.5e-4"
# Drawings: the gnuplot scripts hold the link geometry (animation.hpp, plot.hpp); small and few
# frames, as gnuplot takes most of the time.
for m in m/double_sphere.json v/triple_relative_absolute_friction.json v/quanser_right_ccw.json; do
  add "ipend simulate $m --t-end 2 --pulse 0.2,0,0.1 -q -o run.csv &&" \
      "ipend animate run.csv --model $m --fps 5 --width 160 --height 96 -o run.gif &&" \
      "ipend plot run.csv --model $m --width 320 --height 200 -o run.png"
done
add "ipend export-mjcf v/double_ring_relative.json --name ring -o ring.xml"
add "ipend lqr m/double.json --at 0,0.1,0"
add "ipend lqr m/chain10.json"

if [ "$list_only" -eq 1 ]; then
  printf '%s\n' "${cmds[@]}"
  echo "${#cmds[@]} commands"
  exit 0
fi

# ---------------------------------------------------------------------------------------------
base=$1
head_build=${head_build:-$root/build-same-outputs}
base_sha=$(git rev-parse --verify --quiet "$base^{commit}") || { echo "ipend same_outputs: $base: not a commit" >&2; exit 2; }
jobs=2
flags=(-DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG"
       -DIPEND_BUILD_TESTS=OFF -DIPEND_BUILD_EXAMPLES=OFF -DIPEND_BUILD_PYTHON=OFF)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/ipend-same-outputs.XXXXXX")
cleanup() { rm -rf "$tmp"; }
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

build() {  # label source build_dir: configures when there is no cache, builds the ipend target
  local log=$tmp/build-$1.log
  if [ ! -f "$3/CMakeCache.txt" ]; then
    cmake -S "$2" -B "$3" "${flags[@]}" >"$log" 2>&1 || { tail -30 "$log"; echo "$1: configure failed" >&2; return 1; }
  fi
  cmake --build "$3" --target ipend -j"$jobs" >>"$log" 2>&1 || { tail -30 "$log"; echo "$1: build failed" >&2; return 1; }
}

t=$(now)
# The base is exported and built once per commit, next to the head's build (kept: a second check
# against the same base costs no build).
base_dir=$head_build-base-${base_sha:0:12}
echo "== base: $base_sha, exported and built in $base_dir"
if [ ! -f "$base_dir/exported" ]; then
  rm -rf "$base_dir" && mkdir -p "$base_dir/source"
  git archive "$base_sha" | tar -x -C "$base_dir/source"
  touch "$base_dir/exported"
fi
build base "$base_dir/source" "$base_dir/build"
base_seconds=$(since "$t")
t=$(now)
echo "== head: the working tree, built in $head_build"
build head "$root" "$head_build"
head_seconds=$(since "$t")
# Last-bit differences between compilers or flags are not what this check is about.
cache_value() { sed -n "s/^$1:[A-Z]*=//p" "$2/CMakeCache.txt"; }
for key in CMAKE_CXX_COMPILER CMAKE_BUILD_TYPE CMAKE_CXX_FLAGS_RELEASE CMAKE_CXX_FLAGS; do
  a=$(cache_value "$key" "$base_dir/build") b=$(cache_value "$key" "$head_build")
  if [ "$key" = CMAKE_CXX_COMPILER ]; then a=$(readlink -f "$a") b=$(readlink -f "$b"); fi  # c++ = g++
  [ "$a" = "$b" ] || echo "warning: $key differs: base '$a', head '$b' (numbers may differ in the last bits)"
done
clis=([0]="$base_dir/build/src/ipend" [1]="$(cd "$head_build" && pwd)/src/ipend")
sides=(base head)

# ---------------------------------------------------------------------------------------------
inputs=$tmp/inputs
mkdir -p "$inputs/m" "$inputs/v"
cp "$root"/examples/models/*.json "$inputs/m/"
variants "$inputs/v"

# A command that hangs (a change that makes a run crawl) is cut after 60 s: exit code 124.
ipend() { timeout --foreground 60 "$IPEND_CLI" "$@"; }
usec() { echo "${EPOCHREALTIME/./}"; }  # microseconds, without a process

# Runs the whole list with one CLI in a work folder holding m/ and v/; command I leaves
# runs/SIDE/I.stdout, I.stderr, I.rc and I.files/ (what it wrote, if anything). Few processes
# per command: on the shared 2-core machine a fork costs as much as a small ipend run.
run_side() {  # 0 (base) or 1 (head)
  local side=${sides[$1]} out work i rc f
  out=$tmp/runs/$side work=$tmp/work/$side
  mkdir -p "$out" "$work"
  ln -s "$inputs/m" "$work/m"
  ln -s "$inputs/v" "$work/v"
  (
    cd "$work"
    export LC_ALL=C
    IPEND_CLI=${clis[$1]}
    shopt -s nullglob dotglob
    for i in "${!cmds[@]}"; do
      (eval "${cmds[$i]}") >"$out/$i.stdout" 2>"$out/$i.stderr" </dev/null && rc=0 || rc=$?
      echo "$rc" >"$out/$i.rc"
      written=(*)
      if [ "${#written[@]}" -gt 2 ]; then
        mkdir "$out/$i.files"
        for f in "${written[@]}"; do [ "$f" = m ] || [ "$f" = v ] || mv -- "$f" "$out/$i.files/"; done
      fi
    done
  )
  normalize_stderr "$work" "$out"/*.stderr
}

# Wall times in stderr: simulate's progress lines (a line every 5 s of a run that long) and its
# --report ("0.034 s wall time"), swingup's solve time ("(5 multiplier updates), 0.034 s:");
# and the work folder, should a message name it. Everything else in stderr is compared.
normalize_stderr() {  # work_folder files…: rewrites the files in place
  local work=$1
  shift
  sed -i -E -e '/^ipend simulate: t = .* elapsed$/d' \
            -e 's/, [0-9.]+ s wall time;/, <time> s wall time;/' \
            -e 's/ multiplier updates\), [0-9.]+ s:/ multiplier updates), <time> s:/' \
            -e "s#${work//./\\.}#<work folder>#g" "$@"
}

lines() { awk 'END { print NR }' "$1"; }  # a last line without its newline counts too

excerpt() {  # text byte: up to 50 bytes on either side of the byte
  local from=$(($2 > 50 ? $2 - 50 : 1))
  printf '%s' "$1" | cut -b "$from-$(($2 + 50))"
}

first_diff() {  # base_file head_file: "line L, byte B: base '…' / head '…'" at the first difference
  local out line la lb col
  out=$(cmp -- "$1" "$2" 2>&1) && return 0
  line=1
  [[ $out =~ line\ ([0-9]+) ]] && line=${BASH_REMATCH[1]}
  la=$(sed -n "${line}p" "$1")
  lb=$(sed -n "${line}p" "$2")
  if [ "$la" = "$lb" ]; then  # one file ends there (cmp: EOF on …): show the next line
    line=$((line + 1))
    la=$(sed -n "${line}p" "$1")
    lb=$(sed -n "${line}p" "$2")
  fi
  col=$(cmp <(printf '%s\n' "$la") <(printf '%s\n' "$lb") 2>&1 | sed -n 's/.*byte \([0-9]*\).*/\1/p')
  col=${col:-1}
  [ "$(lines "$1")" -ge "$line" ] && la="'$(excerpt "$la" "$col")'" || la="(end of file)"
  [ "$(lines "$2")" -ge "$line" ] && lb="'$(excerpt "$lb" "$col")'" || lb="(end of file)"
  echo "line $line, byte $col: base $la / head $lb"
}

explain() {  # index of a command whose outputs differ: what differs first
  local a=$tmp/runs/base/$1 b=$tmp/runs/head/$1 d f
  if [ "$(cat "$a.rc")" != "$(cat "$b.rc")" ]; then
    echo "exit code: base $(cat "$a.rc") / head $(cat "$b.rc")"
    return
  fi
  d=$(first_diff "$a.stdout" "$b.stdout"); [ -z "$d" ] || { echo "stdout $d"; return; }
  d=$(first_diff "$a.stderr" "$b.stderr"); [ -z "$d" ] || { echo "stderr $d"; return; }
  mkdir -p "$a.files" "$b.files"
  (cd "$a.files" && find . -type f | LC_ALL=C sort) >"$a.list"
  (cd "$b.files" && find . -type f | LC_ALL=C sort) >"$b.list"
  d=$(first_diff "$a.list" "$b.list"); [ -z "$d" ] || { echo "files written: $d"; return; }
  while read -r f; do
    d=$(first_diff "$a.files/$f" "$b.files/$f"); [ -z "$d" ] || { echo "file ${f#./} $d"; return; }
  done <"$a.list"
  echo "(diff -r saw a difference that the detail could not place)"
}

run_usec=()
for s in 0 1; do
  echo "== running the ${#cmds[@]} commands with the ${sides[$s]} CLI (LC_ALL=C, stdin /dev/null)"
  t=$(usec)
  run_side "$s"
  run_usec[s]=$(($(usec) - t))
done

# One diff over both trees finds the commands that differ; only those are looked at closely.
t=$(usec)
declare -A differs=()
while IFS= read -r line; do
  if [[ $line =~ runs/(base|head)(/|: )([0-9]+)\. ]]; then
    differs[${BASH_REMATCH[3]}]=1
  else
    echo "unexpected: $line"
    differs[-1]=1
  fi
done < <(diff -rq "$tmp/runs/base" "$tmp/runs/head" 2>&1 || true)
passed=0 failed=0
for i in "${!cmds[@]}"; do
  printf -v label '[%3d] %s' "$((i + 1))" "${cmds[$i]}"
  if [ -z "${differs[$i]:-}" ]; then
    echo "same: $label"
    passed=$((passed + 1))
  else
    echo "DIFFERENT: $label: $(explain "$i")"
    failed=$((failed + 1))
  fi
done
[ -z "${differs[-1]:-}" ] || failed=$((failed + 1))
seconds() { awk -v u="$1" 'BEGIN { printf "%.1f", u / 1e6 }'; }
echo "== time: base build $base_seconds s, head build $head_seconds s; commands with the base CLI" \
     "$(seconds "${run_usec[0]}") s, with the head CLI $(seconds "${run_usec[1]}") s; comparison" \
     "$(seconds $(($(usec) - t))) s"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
