# SPDX-License-Identifier: MIT
# Region of attraction sketch from control_region: which initial (theta0, omega0) the saturated
# upright LQR catches with the low and with the high force limit.
#   gnuplot -e "dir='results/control'" examples/plots/control_region.gp
# reads dir/region.csv, writes dir/control_region.png (or out='…'); flow and fhigh label the
# limits (default 5 and 20 N, as control_region).

if (!exists("dir")) dir = 'results/control'
if (!exists("out")) out = dir.'/control_region.png'
if (!exists("width")) width = 760
if (!exists("height")) height = 560
if (!exists("fontsize")) fontsize = 10
if (!exists("flow")) flow = '5'
if (!exists("fhigh")) fhigh = '20'

set terminal pngcairo size width, height font 'sans,'.fontsize noenhanced
set output out
set datafile separator ','
set title 'single.json: is it caught by the upright LQR with |F| <= '.flow.' N or '.fhigh.' N? (cart at rest at x = 0)'
set xlabel 'initial angle theta0 [deg]'
set ylabel 'initial rate omega0 [rad/s]'
set palette maxcolors 4
set palette defined (0 '#d9d9d9', 1 '#d7191c', 2 '#fdae61', 3 '#2c7bb6')
set cbrange [-0.5:3.5]
set cbtics ('lost' 0, flow.' N only' 1, fhigh.' N only' 2, 'both' 3)
set colorbox user origin 0.82, 0.15 size 0.03, 0.7
set rmargin at screen 0.80
deg = 180 / pi
set xrange [-1.5 * deg - 1.5 : 1.5 * deg + 1.5]
set yrange [-8.15 : 8.15]
plot dir.'/region.csv' using ($1 * deg):2:($3 + 2 * $5) with image notitle
