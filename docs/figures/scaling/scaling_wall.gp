# seqalloc report: gnuplot scaling_wall.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'scaling_wall.svg'
set title 'Partitioned rollout: wall time a decision'
set logscale y
set ylabel 'µs'
set logscale x
set xrange [4:250]
set xlabel 'robots n_r'
plot for [i=2:12] 'scaling_wall.dat' using 1:i with linespoints title columnheader(i)
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'scaling_wall.png'
replot
unset output
