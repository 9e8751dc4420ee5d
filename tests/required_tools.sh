#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The programs the tests execute are installed: pdflatex (texlive), octave-cli with the control
# package (octave-control) and gnuplot. Without one, the tests that use it report "skipped"
# (exit 77); the test command registers this check (IPEND_REQUIRE_ALL_TESTS) so that the run then
# fails. It is a test, not a configure check, because the test command installs these while its
# first build compiles (tests/run.sh).
missing=()
for tool in pdflatex octave-cli gnuplot; do
  command -v "$tool" >/dev/null || missing+=("$tool")
done
if [ ${#missing[@]} -eq 0 ] &&
  ! octave-cli --no-window-system --quiet --eval "pkg load control" >/dev/null 2>&1; then
  missing+=("Octave's control package (octave-control)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "not installed: ${missing[*]}; run cmake/install-deps.sh tools"
  exit 1
fi
echo "pdflatex, octave-cli with the control package, gnuplot: installed"
