# seqalloc report: gnuplot paired_diff.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'paired_diff.svg'
set title 'Difference to greedy on the same pipelines (mean, 95 % interval)'
set ylabel 'T - T_{greedy} (time steps)'
set style data histograms
set style histogram errorbars gap 2 lw 1
set style fill solid 0.6 border -1
set boxwidth 0.9
set xzeroaxis lt -1
set xtics rotate by -20
plot 'paired_diff.dat' using 2:3:4:xtic(1) title 'dqn' noenhanced, 'paired_diff.dat' using 5:6:7 title 'rollout (base dqn)' noenhanced
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'paired_diff.png'
replot
unset output
