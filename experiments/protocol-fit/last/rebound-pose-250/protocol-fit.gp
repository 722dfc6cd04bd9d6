set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.png"
set title "rebound: rebound_height at the fitted tilt_max_deg = 180 (range 0 .. 180)"
set xlabel "seed-powder.restitution"
set ylabel "rebound_height (mm)"
set grid
set key below box
set bmargin 7
set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08
plot "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 0 with lines lw 2 lc rgb '#1f77b4' title "demcal at the fitted value", "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 1 with lines lw 2 lc rgb '#1f77b4' dt 2 title "its 95 % band", "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 2 with lines lw 2 lc rgb '#1f77b4' dt 2 title "", "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 3 with lines lw 2 lc rgb '#999999' dt 3 title "demcal at the range's ends", "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 4 with lines lw 2 lc rgb '#999999' dt 3 title "", "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.dat" index 5 with points pt 7 ps 1.3 lc rgb 'black' title "reference"
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/protocol-fit/last/rebound-pose-250/protocol-fit.svg"
replot
