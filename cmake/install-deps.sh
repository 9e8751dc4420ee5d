#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian packages of one package set; only those missing.
#
#   cmake/install-deps.sh [all]   everything ipend builds, tests, benchmarks and plots with (the
#                                 test command, tests/run.sh)
#   cmake/install-deps.sh main    only the main job's (examples/run.sh): a compiler, make, cmake,
#                                 Eigen, Boost (Odeint), nlohmann-json (the examples read the
#                                 model files) and gnuplot (the PNGs and the GIF)
#
# In `all`, texlive (pdflatex) and Octave execute what `ipend equations` exports
# (tests/equations_tools.sh), and Octave's control package checks place/kalman (the tests);
# pybind11, numpy and pytest build and test the Python package (python/), and Dask
# (python3-distributed, ~10 s to install) runs the sweeps on a LocalCluster and a scheduler with
# workers (tests/python/test_sweep.py); clang and its sanitizer runtimes build the instrumented
# tests. On the 2-core VM the whole list installs in ~2 min on a fresh machine (Octave without
# recommends: ~50 s); the main set's figures are in the README ("The two commands").
set -euo pipefail
main=(g++ make cmake libeigen3-dev libboost-dev nlohmann-json3-dev gnuplot-nox)
all=(build-essential cmake ninja-build libeigen3-dev libboost-dev doctest-dev libbenchmark-dev
     nlohmann-json3-dev libcli11-dev gnuplot-nox libmujoco-dev clang libclang-rt-dev
     texlive-latex-base texlive-latex-recommended octave octave-control
     python3 python3-dev python3-numpy python3-pytest python3-setuptools python3-venv pybind11-dev
     python3-distributed)
[ $# -le 1 ] || { echo "install-deps.sh: expected at most one package set (main or all), got $#" >&2; exit 2; }
case "${1:-all}" in
  main) packages=("${main[@]}") ;;
  all) packages=("${all[@]}") ;;
  *) echo "install-deps.sh: unknown package set '$1' (expected main or all)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "ipend: installing ${missing[*]}" >&2
as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
"${as_root[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
