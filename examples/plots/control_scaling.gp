# SPDX-License-Identifier: MIT
# The same LQR code for n = 2 and n = 3 (control_balance's double and triple runs).
#   gnuplot -e "dir='results/control'" examples/plots/control_scaling.gp
# writes dir/control_scaling.png (or out='…').
systems = 'double triple'
name = 'control_scaling'
if (!exists("tmax")) tmax = 8
load 'examples/plots/control_balance.gp'
