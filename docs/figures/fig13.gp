# seqalloc report: gnuplot fig13.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'fig13.svg'
set title 'Fig. 13: T^{greedy}_{lower} - T^{dqn}_{lower}'
set xlabel 'number of robots n_r'
set ylabel 'time steps'
set style data linespoints
set xzeroaxis
plot 'fig12.dat' index 0 using 1:5 title 'n_{sh} = 60' lw 2, 'fig12.dat' index 1 using 1:5 title 'n_{sh} = 30' lw 2
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'fig13.png'
replot
unset output
