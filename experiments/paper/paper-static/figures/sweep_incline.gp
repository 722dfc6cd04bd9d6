set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_incline.png"
set title "incline: sliding_angle against seed-powder.static_friction"
set xlabel "seed-powder.static_friction"
set ylabel "sliding_angle (deg)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
set arrow from 0.7173767446, graph 0 to 0.7173767446, graph 1 nohead dt 3 lw 1.5 lc rgb '#2ca02c'
set label "calibrated 0.7174 [0.7173, 0.7174]" at 0.7173767446, graph 0.04 left offset 0.5,0 tc rgb '#2ca02c' front
plot "experiments/paper/paper-static/figures/sweep_incline.dat" index 0 with points pt 7 ps 1.3  title "run", "experiments/paper/paper-static/figures/sweep_incline.dat" index 1 with lines lw 2 lc rgb '#1f77b4' title "fit: y = -0.3963 + 63.68x - 18.04x^2", "experiments/paper/paper-static/figures/sweep_incline.dat" index 2 with lines lw 2 lc rgb '#1f77b4' dt 2 title "fit: 95 % confidence band", "experiments/paper/paper-static/figures/sweep_incline.dat" index 3 with lines lw 2 lc rgb '#1f77b4' dt 2 title "", 36 with lines dt 2 lw 1.5 lc rgb 'black' title "measured 36"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/sweep_incline.svg"
replot
