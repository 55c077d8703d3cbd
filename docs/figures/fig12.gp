# seqalloc report: gnuplot fig12.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'fig12.svg'
set title 'Fig. 12: lower bounds on the task completion time'
set xlabel 'number of robots n_r'
set ylabel 'time steps'
set style data linespoints
plot 'fig12.dat' index 0 using 1:3 title 'greedy (3), n_{sh} = 60' lw 2, '' index 0 using 1:4 title 'DQN (13), n_{sh} = 60' lw 2, '' index 0 using 1:2 title 'ideal (2), n_{sh} = 60' lw 2 dt 2, 'fig12.dat' index 1 using 1:3 title 'greedy (3), n_{sh} = 30' lw 2, '' index 1 using 1:4 title 'DQN (13), n_{sh} = 30' lw 2, '' index 1 using 1:2 title 'ideal (2), n_{sh} = 30' lw 2 dt 2
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'fig12.png'
replot
unset output
