set terminal pngcairo size 1000,700 font 'sans,11'
set output 'docs/bench/colin27/time_vs_error.png.tmp'
set title 'bccray bench: ch2.nii.gz, 512x512, llvmpipe (LLVM 15.0.6, 256 bits) (vulkan)' noenhanced
set xlabel 'render time (ms; paired with CC trilinear, drift removed)'
set ylabel 'image RMSE against CC trilinear at step 0.1'
set logscale y
set ytics add (0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.15, 0.2, 0.3)
set grid
set key top right
set autoscale xfix
set autoscale yfix
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot 'docs/bench/colin27/plot_cc-volume.dat' with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'CC volume', 'docs/bench/colin27/front_cc-volume.dat' with lines lw 2 lc rgb '#1f77b4' title 'Pareto front, CC volume', 'docs/bench/colin27/plot_bcc-resampled.dat' with points pt 7 ps 1.2 lc rgb '#d62728' title 'BCC resampled from it, 70.7% of the samples', 'docs/bench/colin27/front_bcc-resampled.dat' with lines lw 2 lc rgb '#d62728' title 'Pareto front, BCC resampled from it, 70.7% of the samples'
