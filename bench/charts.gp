# The charts of `strata bench`, drawn from the CSV files in the current
# folder. strata passes: machine (the renderer's name), els (the elevations),
# sizes (rebuild map sizes) and views (frame view sizes), as -e definitions.
set datafile separator ','
set key outside right top
set grid
# every chart is drawn twice: PNG for the report, SVG beside it
terminal(ext) = ext eq 'svg' ? "set terminal svg size 900,560 font 'sans,11'" \
                             : "set terminal pngcairo size 900,560 font 'sans,10'"
error_label = 'see-through + covers-sky (% of rays)'

# 1: error against cost, one chart per elevation and surface model:
# iterations, then GPU time (summary.csv: surface, elevation, family, label,
# iterations, error, GPU ms, texels fetched)
do for [sf in 'smooth columns'] {
  suffix = sf eq 'smooth' ? '' : '_columns'
  do for [e in els] {
    do for [ext in 'png svg'] {
      eval terminal(ext)
      set logscale x
      set ylabel error_label
      set output 'error_vs_iterations'.suffix.'_el'.e.'.'.ext
      set title 'Error against cost at '.e.' degrees, '.sf.' surface, all scenes ('.machine.')'
      set xlabel 'mean iterations per ray (log)'
      plot 'summary.csv' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'relief' ? $5 : 1/0):6 \
             with linespoints lw 2 pt 7 title 'relief (N = 8 .. 256)', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin' ? $5 : 1/0):6 with points pt 5 ps 2 title 'maxmin', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin-paper' ? $5 : 1/0):6 with points pt 9 ps 2 title 'maxmin-paper', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin-naive' ? $5 : 1/0):6 with points pt 11 ps 2 title 'maxmin-naive'
      set output 'error_vs_ms'.suffix.'_el'.e.'.'.ext
      set title 'Error against GPU time at '.e.' degrees, '.sf.' surface ('.machine.')'
      set xlabel 'GPU time per grid of rays (ms, log; the same rays for every method)'
      plot 'summary.csv' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'relief' && $7 > 0 ? $7 : 1/0):6 \
             with linespoints lw 2 pt 7 title 'relief (N = 8 .. 256)', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin' && $7 > 0 ? $7 : 1/0):6 with points pt 5 ps 2 title 'maxmin', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin-paper' && $7 > 0 ? $7 : 1/0):6 with points pt 9 ps 2 title 'maxmin-paper', \
           '' using (strcol(1) eq sf && $2 == e+0 && strcol(3) eq 'maxmin-naive' && $7 > 0 ? $7 : 1/0):6 with points pt 11 ps 2 title 'maxmin-naive'
      unset logscale x
    }
  }
}

# 2: error against elevation at a fixed budget of iterations, both models
# (elevation.csv), and what the smooth model costs maxmin against columns
do for [ext in 'png svg'] {
  eval terminal(ext)
  set output 'error_vs_elevation.'.ext
  set title 'Error against view elevation; relief at N = 32, K = 6 ('.machine.')'
  set xlabel 'elevation (degrees, log)'
  set ylabel error_label
  set logscale x
  plot 'elevation.csv' using 1:2 with linespoints lw 2 pt 7 title 'relief-32-6, smooth', \
       '' using 1:6 with linespoints lw 1 dt 2 pt 6 title 'relief-32-6, columns', \
       '' using 1:3 with linespoints lw 2 pt 5 title 'maxmin, smooth', \
       '' using 1:7 with linespoints lw 1 dt 2 pt 4 title 'maxmin, columns', \
       '' using 1:4 with linespoints lw 2 pt 9 title 'maxmin-paper, smooth', \
       '' using 1:5 with linespoints lw 2 pt 11 title 'maxmin-naive, smooth', \
       '' using 1:9 with linespoints lw 1 dt 2 pt 10 title 'maxmin-naive, columns'
  set output 'smooth_vs_columns.'.ext
  set title 'maxmin, smooth against columns, same rays ('.machine.')'
  set ylabel 'mean iterations per ray'
  set y2label 'GPU ms per grid of rays'
  set y2tics
  plot 'elevation.csv' using 1:10 with linespoints lw 2 pt 5 title 'iterations, smooth', \
       '' using 1:11 with linespoints lw 2 dt 2 pt 4 title 'iterations, columns', \
       '' using 1:($12 > 0 ? $12 : 1/0) axes x1y2 with linespoints lw 1 pt 7 title 'GPU ms, smooth', \
       '' using 1:($13 > 0 ? $13 : 1/0) axes x1y2 with linespoints lw 1 dt 2 pt 6 title 'GPU ms, columns'
  unset y2tics
  unset y2label
  unset logscale x
}

# 3: rebuild time against dirty area, per map size
do for [ext in 'png svg'] {
  eval terminal(ext)
  set output 'rebuild_vs_area.'.ext
  set title 'Incremental GPU rebuild against dirty area ('.machine.')'
  set xlabel 'texels reduced per dab (log)'
  set ylabel 'rebuild time (ms, log)'
  set logscale xy
  plot for [s in sizes] 'rebuild.csv' using ($1 == s+0 ? $6 : 1/0):4 with linespoints lw 2 pt 7 title s.' x '.s.' map', \
       for [s in sizes] 'rebuild.csv' using ($1 == s+0 ? $6 : 1/0):3 with lines dt 2 lw 1 title s.' full rebuild'
  unset logscale xy
}

# 4: frame time against map size
do for [ext in 'png svg'] {
  eval terminal(ext)
  set output 'frame_vs_map.'.ext
  set title 'Editor frames against map size, maxmin with shadows ('.machine.')'
  set xlabel 'map size (texels per side, log)'
  set ylabel 'frame time (ms, log)'
  set logscale x 2
  set logscale y
  # the rows go map by map, the views inside: view i is every nv-th row after the header
  nv = words(views)
  set key inside top left font ',9'
  plot for [i=1:nv] 'frames.csv' every nv::i using 1:6 with linespoints lw 2 pt 7 title word(views,i).' view, painting (redraws what a dab reaches)', \
       for [i=1:nv] 'frames.csv' every nv::i using 1:9 with linespoints lw 1 dt 2 pt 6 title word(views,i).' view, painting, whole view redrawn', \
       for [i=1:nv] 'frames.csv' every nv::i using 1:11 with linespoints lw 1 dt 3 pt 4 title word(views,i).' view, orbiting (reduced resolution)'
  set key outside right top font ''
  unset logscale y
  unset logscale x
}
