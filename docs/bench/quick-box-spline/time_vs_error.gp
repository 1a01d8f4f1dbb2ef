set terminal pngcairo size 1000,700 font 'sans,11'
set output 'docs/bench/quick-box-spline/time_vs_error.png.tmp'
set title 'bccray bench: Marschner-Lobb, 512x512, llvmpipe (LLVM 15.0.6, 256 bits) (vulkan)' noenhanced
set xlabel 'render time (ms; paired with CC trilinear, drift removed)'
set ylabel 'image RMSE against the analytic render'
set logscale y
set ytics add (0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.15, 0.2, 0.3)
set grid
set key top right
set autoscale xfix
set autoscale yfix
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot 'docs/bench/quick-box-spline/plot_cc.dat' with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'CC N^3', 'docs/bench/quick-box-spline/front_cc.dat' with lines lw 2 lc rgb '#1f77b4' title 'Pareto front, CC N^3', 'docs/bench/quick-box-spline/plot_bcc-equivalent.dat' with points pt 7 ps 1.2 lc rgb '#d62728' title 'BCC, 70.7% of the samples', 'docs/bench/quick-box-spline/front_bcc-equivalent.dat' with lines lw 2 lc rgb '#d62728' title 'Pareto front, BCC, 70.7% of the samples', 'docs/bench/quick-box-spline/plot_bcc-same-samples.dat' with points pt 7 ps 1.2 lc rgb '#2ca02c' title 'BCC, same sample count', 'docs/bench/quick-box-spline/front_bcc-same-samples.dat' with lines lw 2 lc rgb '#2ca02c' title 'Pareto front, BCC, same sample count'
