# seqalloc report: gnuplot fig10a.gp
set encoding utf8
set key outside right top
set grid ytics
set terminal svg size 800,500 dynamic enhanced font 'Sans,12'
set output 'fig10a.svg'
set title 'Fig. 10a: case 3 ({/Symbol m}_l = 5), 5 robots'
set ylabel 'task completion time (time steps)'
set style data histograms
set style histogram errorbars gap 2 lw 1
set style fill solid 0.6 border -1
set boxwidth 0.9
set yrange [0:*]
set offsets 0, 0, graph 0.05, 0
plot 'fig10a.dat' using 2:3:xtic(1) title 'greedy' noenhanced, 'fig10a.dat' using 4:5 title 'dqn' noenhanced, 'fig10a.dat' using 6:7 title 'rollout (base dqn)' noenhanced
set terminal pngcairo size 800,500 enhanced font 'Sans,10'
set output 'fig10a.png'
replot
unset output
