#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian packages ipend builds, tests, benchmarks and plots with; only those missing.
# texlive (pdflatex, for the `ipend equations --format latex` test) took 59 s to install on the
# 2-core VM; Octave (~130 packages) is left out, its test skips without it (tests/CMakeLists.txt).
set -euo pipefail
packages=(build-essential cmake libeigen3-dev libboost-dev doctest-dev libbenchmark-dev
          nlohmann-json3-dev libcli11-dev gnuplot-nox libmujoco-dev clang libclang-rt-dev
          texlive-latex-base texlive-latex-recommended)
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
