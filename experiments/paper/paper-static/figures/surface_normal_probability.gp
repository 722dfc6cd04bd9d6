set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_normal_probability.png"
set title "repose surface: normal probability of the residuals"
set xlabel "residual"
set ylabel "normal quantile (Blom)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
plot "experiments/paper/paper-static/figures/surface_normal_probability.dat" index 0 with points pt 7 ps 1.3  title "runs"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_normal_probability.svg"
replot
