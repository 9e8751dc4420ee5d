# SPDX-License-Identifier: MIT
# LQR balancing runs of control_balance: one column per system, rows angles, cart, force.
#   gnuplot -e "dir='results/control'" examples/plots/control_balance.gp
# reads dir/balance_<system>.csv for systems='single double' (default) and writes
# dir/control_balance.png (or out='…'); width, height, fontsize, tmax can be set the same way.

if (!exists("dir")) dir = 'results/control'
if (!exists("systems")) systems = 'single double'
if (!exists("name")) name = 'control_balance'
if (!exists("out")) out = dir.'/'.name.'.png'
if (!exists("width")) width = 1100
if (!exists("height")) height = 760
if (!exists("fontsize")) fontsize = 10
if (!exists("tmax")) tmax = 6

set terminal pngcairo size width, height font 'sans,'.fontsize noenhanced
set output out
set datafile separator ','
set grid
set key top right
set xrange [0:tmax]
set lmargin 10
set style line 1 lc rgb '#1f77b4' lw 2
set style line 2 lc rgb '#d62728' lw 2 dt 2
set style line 3 lc rgb '#2ca02c' lw 2 dt 4
set style line 4 lc rgb '#9467bd' lw 2

file(s) = dir.'/balance_'.s.'.csv'
links(s) = (s eq 'single') ? 1 : ((s eq 'double') ? 2 : 3)
deg = 180 / pi
ncol = words(systems)
set multiplot layout 3, ncol columnsfirst title 'LQR balancing on the full nonlinear model, from rest with every link tilted (u = -K (z - z*))'
do for [k = 1:ncol] {
  s = word(systems, k)
  set title s.' pendulum'
  set ylabel 'angles [deg]'
  unset xlabel
  plot for [i = 1:links(s)] file(s) using 't':(column('theta'.i) * deg) with lines ls i title 'theta'.i
  unset title
  set ylabel 'cart x [m]'
  plot file(s) using 't':'x' with lines ls 4 notitle
  set ylabel 'force F [N]'
  set xlabel 't [s]'
  plot file(s) using 't':'force' with lines ls 1 lc rgb '#d62728' dt 1 notitle
}
unset multiplot
