set datafile separator ','
set grid
set key bottom right
set title 'Training: coverage per episode (mean over seeds, min-max band)'
set xlabel 'episode'
set ylabel 'coverage'
set terminal pngcairo size 1000,560
set output 'results/plots/training_coverage.png'
plot 'results/training_firl.csv' skip 1 using 1:3:4 with filledcurves fs transparent solid 0.15 noborder lc rgb '#1f77b4' notitle, 'results/training_firl.csv' skip 1 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'FIRL', 'results/training_gnn.csv' skip 1 using 1:3:4 with filledcurves fs transparent solid 0.15 noborder lc rgb '#d62728' notitle, 'results/training_gnn.csv' skip 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'GNN', 'results/training_mlp.csv' skip 1 using 1:3:4 with filledcurves fs transparent solid 0.15 noborder lc rgb '#2ca02c' notitle, 'results/training_mlp.csv' skip 1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'MLP'
set terminal svg size 1000,560
set output 'results/plots/training_coverage.svg'
replot
