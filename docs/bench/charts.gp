set datafile separator ','
set key outside right top
set grid
machine = 'llvmpipe (LLVM 15.0.6, 256 bits)'
els = '60 30 15 5 2 1'
# 1: error against cost, one chart per elevation
do for [e in els] {
  do for [fmt in 'pngcairo svg'] {
    if (fmt eq 'svg') { set terminal svg size 900,560 font 'sans,11'; ext = 'svg' } else { set terminal pngcairo size 900,560 font 'sans,10'; ext = 'png' }
    set output 'error_vs_iterations_el'.e.'.'.ext
    set title 'Error against cost at '.e.' degrees elevation, all scenes ('.machine.')'
    set xlabel 'mean iterations per ray (log)'
    set ylabel 'see-through + covers-sky (% of rays)'
    set logscale x
    plot 'summary.csv' using ($1 == e+0 && strcol(2) eq 'relief' ? $4 : 1/0):($5) with linespoints lw 2 pt 7 title 'relief (N = 8 .. 256)', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin' ? $4 : 1/0):($5) with points pt 5 ps 2 title 'maxmin', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin-paper' ? $4 : 1/0):($5) with points pt 9 ps 2 title 'maxmin-paper', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin-naive' ? $4 : 1/0):($5) with points pt 11 ps 2 title 'maxmin-naive'
    unset logscale x
  }
}
# 1b: error against GPU time (a trace of the grid), where a GPU was used
do for [e in els] {
  do for [fmt in 'pngcairo svg'] {
    if (fmt eq 'svg') { set terminal svg size 900,560 font 'sans,11'; ext = 'svg' } else { set terminal pngcairo size 900,560 font 'sans,10'; ext = 'png' }
    set output 'error_vs_ms_el'.e.'.'.ext
    set title 'Error against GPU time at '.e.' degrees elevation ('.machine.')'
    set xlabel 'GPU time per grid of rays (ms, log; the same rays for every method)'
    set ylabel 'see-through + covers-sky (% of rays)'
    set logscale x
    plot 'summary.csv' using ($1 == e+0 && strcol(2) eq 'relief' && $6 > 0 ? $6 : 1/0):($5) with linespoints lw 2 pt 7 title 'relief (N = 8 .. 256)', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin' && $6 > 0 ? $6 : 1/0):($5) with points pt 5 ps 2 title 'maxmin', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin-paper' && $6 > 0 ? $6 : 1/0):($5) with points pt 9 ps 2 title 'maxmin-paper', \
         '' using ($1 == e+0 && strcol(2) eq 'maxmin-naive' && $6 > 0 ? $6 : 1/0):($5) with points pt 11 ps 2 title 'maxmin-naive'
    unset logscale x
  }
}
# 2: error against elevation at a fixed budget of iterations
do for [fmt in 'pngcairo svg'] {
  if (fmt eq 'svg') { set terminal svg size 900,560 font 'sans,11'; ext = 'svg' } else { set terminal pngcairo size 900,560 font 'sans,10'; ext = 'png' }
  set output 'error_vs_elevation.'.ext
  set title 'Error against view elevation; relief at N = 32, K = 6 (about the budget of maxmin) ('.machine.')'
  set xlabel 'elevation (degrees, log)'
  set ylabel 'see-through + covers-sky (% of rays)'
  set logscale x
  plot 'elevation.csv' using 1:2 with linespoints lw 2 pt 7 title 'relief-32-6', '' using 1:3 with linespoints lw 2 pt 5 title 'maxmin', '' using 1:4 with linespoints lw 2 pt 9 title 'maxmin-paper', '' using 1:5 with linespoints lw 2 pt 11 title 'maxmin-naive'
  unset logscale x
}
# 3: rebuild time against dirty area, per map size
sizes = '512 1024 2048 4096'
do for [fmt in 'pngcairo svg'] {
  if (fmt eq 'svg') { set terminal svg size 900,560 font 'sans,11'; ext = 'svg' } else { set terminal pngcairo size 900,560 font 'sans,10'; ext = 'png' }
  set output 'rebuild_vs_area.'.ext
  set title 'Incremental GPU rebuild against dirty area ('.machine.')'
  set xlabel 'texels reduced per dab (log)'
  set ylabel 'rebuild time (ms, log)'
  set logscale xy
  plot for [s in sizes] 'rebuild.csv' using ($1 == s+0 ? $6 : 1/0):4 with linespoints lw 2 pt 7 title s.' x '.s.' map', for [s in sizes] 'rebuild.csv' using ($1 == s+0 ? $6 : 1/0):3 with lines dt 2 lw 1 title s.' full rebuild'
  unset logscale xy
}
# 4: frame time against map size
views = '512 1024'
do for [fmt in 'pngcairo svg'] {
  if (fmt eq 'svg') { set terminal svg size 900,560 font 'sans,11'; ext = 'svg' } else { set terminal pngcairo size 900,560 font 'sans,10'; ext = 'png' }
  set output 'frame_vs_map.'.ext
  set title 'Editor frame time against map size, maxmin with shadows ('.machine.')'
  set xlabel 'map size (texels per side, log)'
  set ylabel 'frame time (ms)'
  set logscale x 2
  plot for [v in views] 'frames.csv' using ($2 == v+0 ? $1 : 1/0):3 smooth unique with linespoints lw 2 pt 7 title v.' x '.v.' view, still', for [v in views] 'frames.csv' using ($2 == v+0 ? $1 : 1/0):5 smooth unique with linespoints lw 1 dt 2 pt 6 title v.' x '.v.' view, painting'
  unset logscale x
}
