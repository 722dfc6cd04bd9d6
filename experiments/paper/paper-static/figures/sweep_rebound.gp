set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_rebound.png"
set title "rebound: rebound_height against seed-powder.restitution"
set xlabel "seed-powder.restitution"
set ylabel "rebound_height (mm)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
set arrow from 0.356925171, graph 0 to 0.356925171, graph 1 nohead dt 3 lw 1.5 lc rgb '#2ca02c'
set label "calibrated 0.3569 [0.3325, 0.3813]" at 0.356925171, graph 0.04 left offset 0.5,0 tc rgb '#2ca02c' front
plot "experiments/paper/paper-static/figures/sweep_rebound.dat" index 0 with points pt 7 ps 1.3  title "run", "experiments/paper/paper-static/figures/sweep_rebound.dat" index 1 with lines lw 2 lc rgb '#1f77b4' title "fit: y = 3.048 - 14.97x + 80.9x^2", "experiments/paper/paper-static/figures/sweep_rebound.dat" index 2 with lines lw 2 lc rgb '#1f77b4' dt 2 title "fit: 95 % confidence band", "experiments/paper/paper-static/figures/sweep_rebound.dat" index 3 with lines lw 2 lc rgb '#1f77b4' dt 2 title "", 8.01 with lines dt 2 lw 1.5 lc rgb 'black' title "measured 8.01"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_rebound.svg"
replot
