#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The test command: installs what is missing (Debian packages), builds the library's tests, the
# CLI, the Python package and the README's quickstart example, and runs every test twice: an
# optimized GCC build (with the pytest files and the doc-output check), then a Clang build under
# AddressSanitizer + UndefinedBehaviorSanitizer (with short libFuzzer runs; no Python package:
# an instrumented extension needs the ASan runtime preloaded into the interpreter). Two compilers see every line
# (Clang's run found an in-place aliasing bug that GCC's code happened to hide), and Clang builds
# the instrumented tests in about half GCC's time. (The other example programs are the main job's,
# examples/run.sh; their experiment code is tested through examples/paper_experiments.hpp.)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

# Every doctest process records the cases it executed (tests/main.cpp, IPEND_TEST_RECORD_DIR);
# at the end each build's executed cases must be exactly its defined ones, each once.
fresh_record() { rm -rf "$1/executed-cases" && mkdir -p "$1/executed-cases"; }
case_counts() {  # build folder, label: prints the counts, fails on a mismatch
  local defined=0 executed distinct n exe
  for exe in "$1/tests/ipend_tests" "$1/tests/ipend_no_malloc_tests"; do
    [ -x "$exe" ] || continue  # the sanitizer build has no allocation-check executable
    n=$("$exe" --count | sed -n 's/.*test cases passing the current filters: \([0-9]*\).*/\1/p')
    defined=$((defined + n))
  done
  executed=$(cat "$1"/executed-cases/*.cases | wc -l)
  distinct=$(cat "$1"/executed-cases/*.cases | LC_ALL=C sort -u | wc -l)
  echo "== $2: $executed doctest cases executed ($distinct distinct) of $defined defined"
  [ "$defined" -gt 0 ] && [ "$executed" -eq "$defined" ] && [ "$distinct" -eq "$defined" ]
}

# Ninja, not Make: it schedules every object of the build at once, so the test sources compile
# while the CLI, the Python module and the instantiation library do (Make holds a target's objects
# until the targets it depends on are linked, and left one core idle for ~50 s).
# A build folder configured earlier with another generator (Make, before) is started afresh.
ninja_folder() { [ ! -f "$1/CMakeCache.txt" ] || grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$1/CMakeCache.txt" || rm -rf "$1"; }
ninja_folder build-test
ninja_folder build-sanitize
# What the first build configures and compiles with first; the programs the tests execute and the
# second build's compiler (cmake/install-deps.sh tools: Clang, texlive, Octave, gnuplot) install
# in the background while it compiles. On a new machine of this project's kind (a debootstrap
# chroot with its packages) the whole command took 731 s so, against 778 s with every install
# first: their unpacking competes with the compiler, but their downloads and waits do not.
# The tests start once they are in (tests/required_tools.sh checks them).
bash cmake/install-deps.sh build
# Not root: sudo asks for the password now, not from the background.
if [ "$(id -u)" -ne 0 ] && [ -n "$(bash cmake/install-deps.sh --missing tools)" ]; then sudo -v; fi
mkdir -p build-test
tools_log=$PWD/build-test/install-tools.log
bash cmake/install-deps.sh tools >"$tools_log" 2>&1 &
tools_pid=$!
# A failed build still lets the installation finish (apt's lock is then free again).
trap 'wait "$tools_pid" 2>/dev/null || true' EXIT
echo "== optimized build (build-test/, GCC) [${SECONDS} s]"
# -O2, not CMake's Release -O3: 12 % less compile time (measured on test_crba.cpp), and the level
# most code ships at (the CLI and the Python module the tests run; the test sources themselves
# compile at -O1, tests/CMakeLists.txt); the examples and benchmarks build at -O3 (examples/run.sh,
# bench/run.sh).
cmake -G Ninja -S . -B build-test -DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
  -DIPEND_BUILD_EXAMPLES=OFF -DIPEND_REQUIRE_ALL_TESTS=ON
cmake --build build-test -j"$jobs"
if ! wait "$tools_pid"; then
  echo "== FAILED: installing the test tools (cmake/install-deps.sh tools) [${SECONDS} s]:"
  cat "$tools_log"
  exit 1
fi
[ ! -s "$tools_log" ] || cat "$tools_log"
echo "== optimized tests [${SECONDS} s]"
fresh_record build-test
IPEND_TEST_RECORD_DIR="$PWD/build-test/executed-cases" ctest --test-dir build-test --output-on-failure -j"$jobs"

# Debug keeps Eigen's own assertions on (sizes, autodiff coherence); -O0 with line tables only
# (-g1, enough for the sanitizers' stack traces) halves the instrumented build against -O1 -g (the
# instrumented suite then runs in ~2.5 min with ctest -j2, against ~25 s optimized). The tests and
# the CLI compile as unity groups in both builds (tests/CMakeLists.txt, src/CMakeLists.txt).
# UBSan runs every check but three (IPEND_UBSAN_SKIP), whose faults this build catches otherwise:
# a null or wrapped-around pointer that is dereferenced is an ASan report (or a SEGV it reports),
# and a misaligned Eigen object fails Eigen's own alignment assertion, on in Debug. The checks
# that find numeric and logic faults stay: signed overflow, shifts, division by zero, float-to-int
# conversions out of range, invalid bool and enum values, array bounds, missing returns, and the
# dynamic type of polymorphic objects (vptr). Leaving the three out took this build from 276 s to
# 200 s on a fresh clone, and its tests from 98 s to 71 s.
echo "== sanitizer build (build-sanitize/, Clang) [${SECONDS} s]"
cmake -G Ninja -S . -B build-sanitize -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O0 -g1" -DIPEND_SANITIZE=ON -DIPEND_UBSAN_SKIP=alignment,null,pointer-overflow \
  -DIPEND_BUILD_EXAMPLES=OFF -DIPEND_REQUIRE_ALL_TESTS=ON -DIPEND_FUZZ=ON
cmake --build build-sanitize -j"$jobs"
echo "== sanitizer tests [${SECONDS} s]"
fresh_record build-sanitize
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
IPEND_TEST_RECORD_DIR="$PWD/build-sanitize/executed-cases" ctest --test-dir build-sanitize --output-on-failure -j"$jobs"

status=0
case_counts build-test "optimized build" || status=1
case_counts build-sanitize "sanitizer build" || status=1
if [ "$status" -ne 0 ]; then
  echo "== FAILED: executed doctest cases differ from the defined ones [${SECONDS} s]"
  exit 1
fi
echo "== all tests passed [${SECONDS} s]"
