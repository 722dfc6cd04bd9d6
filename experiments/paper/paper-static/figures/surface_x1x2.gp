set terminal pngcairo size 800,650 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_x1x2.png"
set title "repose surface"
set xlabel "powder-powder.rolling_friction"
set ylabel "powder-powder.surface_energy"
set cblabel "repose_angle (deg)"
set view map
set contour base
set cntrparam levels 10
set cntrlabel format '%.1f' font ',8'
unset surface
set table "experiments/paper/paper-static/figures/surface_x1x2.contours"
splot "experiments/paper/paper-static/figures/surface_x1x2.dat" with lines
unset table
set cntrparam levels discrete 41.69
set table "experiments/paper/paper-static/figures/surface_x1x2.marked"
splot "experiments/paper/paper-static/figures/surface_x1x2.dat" with lines
unset table
unset contour
set surface
set xrange [0.10999999999999999:0.19]
set yrange [0.0006000000000000001:0.0014]
set palette rgb 33,13,10
set key outside bottom
plot "experiments/paper/paper-static/figures/surface_x1x2.dat" using 1:2:3 with image notitle, "experiments/paper/paper-static/figures/surface_x1x2.contours" with lines lc rgb 'white' notitle, "experiments/paper/paper-static/figures/surface_x1x2.marked" with lines lw 3 lc rgb 'black' title "41.69", "experiments/paper/paper-static/figures/surface_x1x2.points" with points pt 7 ps 1.1 lc rgb 'black' title "design points", "experiments/paper/paper-static/figures/surface_x1x2.marks" with points pt 2 ps 2.5 lw 3 lc rgb 'red' title "calibrated"
set terminal svg size 800,650 font 'sans,11' noenhanced
set output "experiments/paper/paper-static/figures/surface_x1x2.svg"
replot
