#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian packages ipend builds, tests, benchmarks and plots with; only those missing.
# texlive (pdflatex) and Octave execute what `ipend equations` exports (tests/equations_tools.sh);
# pybind11, numpy and pytest build and test the Python package (python/). On the 2-core VM the
# whole list installs in ~2 min on a fresh machine (Octave without recommends: ~50 s).
set -euo pipefail
packages=(build-essential cmake libeigen3-dev libboost-dev doctest-dev libbenchmark-dev
          nlohmann-json3-dev libcli11-dev gnuplot-nox libmujoco-dev clang libclang-rt-dev
          texlive-latex-base texlive-latex-recommended octave
          python3 python3-dev python3-numpy python3-pytest python3-setuptools python3-venv pybind11-dev)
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
