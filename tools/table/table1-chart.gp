# The sorting table (launch.sh's table1.csv) as a grouped bar chart: mean TP,
# FP, FN, TN over seeds per row (expert or learned behaviour), PNG and PDF.
# usage: gnuplot -e "csv='DIR/table1.csv'; out='DIR/table1'" tools/table/table1-chart.gp
set datafile separator ','
set style data histogram
set style histogram cluster gap 1.2
set style fill solid 0.85 border -1
set boxwidth 0.9
set grid ytics lc rgb '#dddddd'
set yrange [0:*]
set offsets 0, 0, graph 0.12, 0
set ylabel 'onions (mean over seeds)'
set title 'Sorting outcomes per behaviour' noenhanced
set key top right opaque box
set xtics rotate by -25 noenhanced
set format y '%g'
# Row label: Expert <behaviour> or <method> (<matched expert>).
paper(s) = s eq 'memtirl' ? 'ME-MTIRL' : s eq 'dpmbirl' ? 'DPM-BIRL' : s eq 'emmlirl' ? 'EM-MLIRL' : s
lab(i) = stringcolumn(1) eq 'Expert' ? 'Expert '.stringcolumn(3) : paper(stringcolumn(1)).' ('.stringcolumn(3).')'
do for [t in 'png pdf'] {
  if (t eq 'png') { set terminal pngcairo size 1000,560 font 'DejaVu Sans,11' } else { set terminal pdfcairo size 6.5in,3.6in font 'DejaVu Sans,8' }
  set output out.'.'.t
  plot csv skip 1 using 5:xtic(lab(0)) title 'TP' lc rgb '#009E73', \
       '' skip 1 using 6 title 'FP' lc rgb '#D55E00', \
       '' skip 1 using 7 title 'FN' lc rgb '#E69F00', \
       '' skip 1 using 8 title 'TN' lc rgb '#0072B2'
  unset output
}
