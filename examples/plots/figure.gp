# SPDX-License-Identifier: MIT
# Plots one of the paper's figures from the CSV files the fig*_ programs write:
#   gnuplot -e "fig='fig5'; dir='results'" examples/plots/figure.gp
# reads dir/fig5_<variant>.csv and writes dir/fig5.png (or out='…'); width, height and
# font size (or panel, the height of one panel) can be set the same way (the docs/ images use a smaller size); term='png' picks
# the libgd terminal where pngcairo is missing; stride=N plots every N-th sample.
# One panel per coordinate (cart position x, then every angle), one curve per variant.

if (!exists("fig")) fig = 'fig5'
if (!exists("dir")) dir = 'results'
if (!exists("out")) out = dir.'/'.fig.'.png'

if (fig eq 'fig5') {
  variants = 'complete simplified'; links = 1
  ttl = 'Figure 5: single pendulum, complete vs simplified model'
} else { if (fig eq 'fig6') {
  variants = 'none sphere cylinder ring'; links = 2
  ttl = 'Figure 6: double pendulum, weight on link 2 (0.25 kg)'
} else { if (fig eq 'fig7') {
  variants = 'top left bottom right'; links = 1
  ttl = 'Figure 7: single pendulum, angle reference (cw)'
} else { if (fig eq 'fig8') {
  variants = 'cw ccw'; links = 2
  ttl = 'Figure 8: double pendulum, angle direction (reference top)'
} else {
  print 'figure.gp: unknown fig '.fig.' (expected fig5, fig6, fig7 or fig8)'
  exit status 1
}}}}
ttl = ttl.' — push F = 0.2 N for 0 ≤ t < 0.1 s from upright at rest'

if (!exists("width")) width = 1000
if (!exists("panel")) panel = 260
if (!exists("height")) height = panel * (links + 1) + 40
if (!exists("fontsize")) fontsize = 10
if (!exists("stride")) stride = 1

if (!exists("term")) term = 'pngcairo'
if (term eq 'pngcairo') {
  set terminal pngcairo size width, height font 'sans,'.fontsize noenhanced
} else {
  set terminal png size width, height font 'sans,'.fontsize noenhanced
}
set output out
set datafile separator ','
set grid
set key outside right top
set xlabel 't [s]'
set lmargin 12
set rmargin 16
set style line 1 lc rgb '#1f77b4' lw 2.4 dt 1
set style line 2 lc rgb '#d62728' lw 1.8 dt 2
set style line 3 lc rgb '#2ca02c' lw 1.6 dt 4
set style line 4 lc rgb '#ff7f0e' lw 1.2 dt 5

file(v) = dir.'/'.fig.'_'.v.'.csv'
set multiplot layout links + 1, 1 title ttl
set ylabel 'x [m]  (cart)'
plot for [i = 1:words(variants)] file(word(variants, i)) every stride using 't':'x' \
     with lines ls i title word(variants, i)
unset key
do for [k = 1:links] {
  set ylabel sprintf('theta%d [rad]', k)
  plot for [i = 1:words(variants)] file(word(variants, i)) every stride using 't':(column(sprintf('theta%d', k))) \
       with lines ls i title word(variants, i)
}
unset multiplot
