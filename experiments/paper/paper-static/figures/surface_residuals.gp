set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_residuals.png"
set title "repose surface: residuals against predicted"
set xlabel "predicted repose_angle (deg)"
set ylabel "residual"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
plot "experiments/paper/paper-static/figures/surface_residuals.dat" index 0 with points pt 7 ps 1.3  title "runs", 0 with lines dt 2 lw 1.5 lc rgb 'black' title "zero"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_residuals.svg"
replot
