#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian packages of one package set; only those missing.
#
#   cmake/install-deps.sh [all]   everything ipend builds, tests, benchmarks and plots with: the
#                                 sets build and tools below
#   cmake/install-deps.sh build   what the test command's optimized build configures and compiles
#                                 with: compiler, CMake, Ninja, the libraries, MuJoCo (the peer of
#                                 tests/test_mjcf.cpp), Python's development files, numpy, pybind11,
#                                 pytest and Dask (which the configure step checks for)
#   cmake/install-deps.sh tools   what the tests execute and the second build compiles with: clang
#                                 and its sanitizer runtimes, texlive (pdflatex) and Octave with its
#                                 control package (they run what `ipend equations` exports:
#                                 tests/equations_tools.sh; Octave's control package checks
#                                 place/kalman), gnuplot, and Google Benchmark (bench/). The test
#                                 command installs these while its first build compiles.
#   cmake/install-deps.sh main    only the main job's (examples/run.sh): a compiler, make, cmake,
#                                 Eigen, Boost (Odeint), nlohmann-json (the examples read the
#                                 model files) and gnuplot (the PNGs and the GIF)
#   cmake/install-deps.sh --missing SET   prints the packages of SET not installed; installs none
#
# On the 2-core VM the whole list installs in ~2 min on a fresh machine (Octave without
# recommends: ~50 s); the main set's figures are in the README ("The two commands").
set -euo pipefail
main=(g++ make cmake libeigen3-dev libboost-dev nlohmann-json3-dev gnuplot-nox)
build=(build-essential cmake ninja-build libeigen3-dev libboost-dev doctest-dev nlohmann-json3-dev
       libcli11-dev libmujoco-dev python3 python3-dev python3-numpy python3-pytest python3-setuptools
       python3-venv pybind11-dev python3-distributed)
tools=(clang libclang-rt-dev texlive-latex-base texlive-latex-recommended octave octave-control
       gnuplot-nox libbenchmark-dev)
list_only=0
if [ "${1:-}" = --missing ]; then
  list_only=1
  shift
fi
[ $# -le 1 ] || { echo "install-deps.sh: expected at most one package set (all, build, tools or main), got $#" >&2; exit 2; }
case "${1:-all}" in
  main) packages=("${main[@]}") ;;
  build) packages=("${build[@]}") ;;
  tools) packages=("${tools[@]}") ;;
  all) packages=("${build[@]}" "${tools[@]}") ;;
  *) echo "install-deps.sh: unknown package set '$1' (expected all, build, tools or main)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "$list_only" -eq 1 ]; then
  [ ${#missing[@]} -eq 0 ] || echo "${missing[*]}"
  exit 0
fi
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "ipend: installing ${missing[*]}" >&2
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
"${as_root[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
