set terminal pngcairo size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/screening_pareto.png"
set title "Plackett-Burman screening: effects"
set xlabel "|effect| on repose_angle (deg)"
set grid x
set style fill solid 0.6
unset key
set yrange [-0.7:6.7]
set ytics nomirror
set style textbox opaque noborder
set arrow from 2.3126697293205347,-0.7 to 2.3126697293205347,6.5 nohead dt 2 lw 1.5 front
set label "t limit (alpha 0.05)" at 2.3126697293205347,-0.7 left offset 0.3,0.6 front boxed
set arrow from 0.757094162325219,-0.7 to 0.757094162325219,6.5 nohead dt 2 lw 1.5 front
set label "Lenth ME" at 0.757094162325219,-0.7 left offset 0.3,1.7999999999999998 front boxed
set xrange [0:19.459557668788477]
plot "experiments/paper/paper-static/figures/screening_pareto.dat" using (abs($2)/2):1:(abs($2)/2):(0.35):ytic(3) with boxxyerror
set terminal svg size 900,600 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/screening_pareto.svg"
replot
