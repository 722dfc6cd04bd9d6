set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_rolling.png"
set title "rolling: rolling_distance against seed-powder.rolling_friction"
set xlabel "seed-powder.rolling_friction"
set ylabel "rolling_distance (mm)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
plot "experiments/paper/paper-static/figures/sweep_rolling.dat" index 0 with points pt 7 ps 1.3  title "run", "experiments/paper/paper-static/figures/sweep_rolling.dat" index 1 with lines lw 2 lc rgb '#1f77b4' title "fit: y = -44.11 + 684.6x - 1499x^2", "experiments/paper/paper-static/figures/sweep_rolling.dat" index 2 with lines lw 2 lc rgb '#1f77b4' dt 2 title "fit: 95 % confidence band", "experiments/paper/paper-static/figures/sweep_rolling.dat" index 3 with lines lw 2 lc rgb '#1f77b4' dt 2 title "", 69.2 with lines dt 2 lw 1.5 lc rgb 'black' title "measured 69.2"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_rolling.svg"
replot
