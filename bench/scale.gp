# The chart of `strata bench scale`, from scale.csv in the current folder
# (size, layers, command, wall_s, peak_rss_mib). strata passes machine.
set datafile separator ','
set datafile missing NaN
set grid
set key inside top left font ',9'
terminal(ext) = ext eq 'svg' ? "set terminal svg size 1100,480 font 'sans,11'" \
                             : "set terminal pngcairo size 1100,480 font 'sans,10'"
row(l, c) = (column(2) == l && strcol(3) eq c)
do for [ext in 'png svg'] {
  eval terminal(ext)
  set output 'scale.'.ext
  set multiplot layout 1,2 title 'Big maps: commands from a cold start ('.machine.')'
  set logscale x 2
  set logscale y
  set xlabel 'map size (texels per side, log)'
  set ylabel 'wall time (s, log)'
  plot for [c in 'decode-1-thread info render sculpt edit'] 'scale.csv' \
         using (row(4, c) ? $1 : NaN):4 with linespoints lw 2 pt 7 title c.', 4 layers', \
       for [c in 'decode-1-thread render edit'] 'scale.csv' \
         using (row(1, c) ? $1 : NaN):4 with linespoints lw 1 dt 2 pt 6 title c.', height field', \
       for [c in 'render edit'] 'scale.csv' \
         using (row(2, c) ? $1 : NaN):4 with linespoints lw 1 dt 3 pt 4 title c.', one block'
  set ylabel 'peak resident memory (MiB, log)'
  plot for [c in 'decode-1-thread info render sculpt edit'] 'scale.csv' \
         using (row(4, c) ? $1 : NaN):5 with linespoints lw 2 pt 7 title c.', 4 layers', \
       for [c in 'decode-1-thread render edit'] 'scale.csv' \
         using (row(1, c) ? $1 : NaN):5 with linespoints lw 1 dt 2 pt 6 title c.', height field', \
       for [c in 'render edit'] 'scale.csv' \
         using (row(2, c) ? $1 : NaN):5 with linespoints lw 1 dt 3 pt 4 title c.', one block'
  unset multiplot
  unset logscale x
  unset logscale y
}
