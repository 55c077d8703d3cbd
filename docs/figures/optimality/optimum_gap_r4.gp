# seqalloc report: gnuplot optimum_gap_r4.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'optimum_gap_r4.svg'
set title 'Mean gap to the optimum, 4 robots'
set xlabel 'n_s (segments)'
set ylabel 'gap to the optimum (% of the optimum)'
set yrange [*<0:*]
set offsets 0, 0, graph 0.05, 0
set key below
plot 'optimum_gap_r4.dat' index 0 using 1:2 with linespoints lw 2 title 'dqn [model=../results/paper/dqn_case1.bin]' noenhanced, 'optimum_gap_r4.dat' index 1 using 1:2 with linespoints lw 2 title 'dqn [model=../results/paper/dqn_case1_k2.bin]' noenhanced, 'optimum_gap_r4.dat' index 2 using 1:2 with linespoints lw 2 title 'dqn [model=../results/paper/dqn_case1_k3.bin]' noenhanced, 'optimum_gap_r4.dat' index 3 using 1:2 with linespoints lw 2 title 'greedy' noenhanced, 'optimum_gap_r4.dat' index 4 using 1:2 with linespoints lw 2 title 'rollout' noenhanced, 'optimum_gap_r4.dat' index 5 using 1:2 with linespoints lw 2 title 'rollout [horizon=32;samples=4]' noenhanced
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'optimum_gap_r4.png'
replot
unset output
