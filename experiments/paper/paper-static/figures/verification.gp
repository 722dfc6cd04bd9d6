set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/verification.png"
set title "Verification runs at the calibrated point"
set xlabel "verification run"
set ylabel "repose_angle (deg)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
set xtics 1
set mxtics 1
set format x '%.0f'
plot "experiments/paper/paper-static/figures/verification.dat" index 0 with points pt 7 ps 1.3  title "runs (new seeds)", "experiments/paper/paper-static/figures/verification.dat" index 1 with lines lw 2 lc rgb '#1f77b4' title "mean 42.15", "experiments/paper/paper-static/figures/verification.dat" index 2 with lines lw 2 lc rgb '#1f77b4' dt 3 title "mean: 95 % interval", "experiments/paper/paper-static/figures/verification.dat" index 3 with lines lw 2 lc rgb '#1f77b4' dt 3 title "", "experiments/paper/paper-static/figures/verification.dat" index 4 with lines lw 2 lc rgb '#d62728' dt 4 title "measured ± spread", "experiments/paper/paper-static/figures/verification.dat" index 5 with lines lw 2 lc rgb '#d62728' dt 4 title "", 41.69 with lines dt 2 lw 1.5 lc rgb 'black' title "measured"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/verification.svg"
replot
