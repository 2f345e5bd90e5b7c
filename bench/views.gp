# The charts of `strata bench views`, from views.csv and views_scale.csv in
# the current folder (columns as views.c writes them). strata passes
# machine.
set datafile separator ','
set datafile missing NaN
set grid ytics
terminal(ext) = ext eq 'svg' ? "set terminal svg size 1200,860 font 'sans,11'" \
                             : "set terminal pngcairo size 1200,860 font 'sans,10'"
names = 'default outside-15 outside-5 outside-1 first-person under-overhang side top light-high light-low'
vi(s) = sum [i = 1:words(names)] (word(names, i) eq s ? i : 0)
series = 'smooth:maxmin columns:maxmin smooth:maxmin-paper smooth:relief-16-6 columns:relief-16-6'
sf(k) = substr(word(series, k), 1, strstrt(word(series, k), ':') - 1)
me(k) = substr(word(series, k), strstrt(word(series, k), ':') + 1, 99)
pick(k) = strcol(1) eq 'default' && strcol(3) eq sf(k) && strcol(4) eq me(k)
off(k) = (k - 3) * 0.16
set xtics () nomirror rotate by -30 font ',9'
do for [i = 1:words(names)] { set xtics add (word(names, i) i) }
set xrange [0.4:words(names) + 0.6]
set style fill solid 0.8 border -1
set boxwidth 0.15
set yrange [0:*]
set key outside right top font ',9'
do for [ext in 'png svg'] {
  eval terminal(ext)
  set output 'views_cost.'.ext
  set multiplot layout 2,1 title 'What the views cost: the default scene ('.machine.')'
  set ylabel 'render time (ms)'
  plot for [k = 1:words(series)] 'views.csv' \
         using (pick(k) ? vi(strcol(5)) + off(k) : NaN):7 with boxes title word(series, k)
  set ylabel 'iterations per pixel (camera + shadow)'
  plot for [k = 1:words(series)] 'views.csv' \
         using (pick(k) ? vi(strcol(5)) + off(k) : NaN):8 with boxes title word(series, k)
  unset multiplot
}
set autoscale x
set autoscale y
set xtics auto norotate font ',10'
set logscale x 2
set grid
set key inside top left font ',9'
vs(s, v, m) = strcol(3) eq s && strcol(5) eq v && strcol(4) eq m
do for [ext in 'png svg'] {
  eval (ext eq 'svg' ? "set terminal svg size 1100,480 font 'sans,11'" \
                     : "set terminal pngcairo size 1100,480 font 'sans,10'")
  set output 'views_scale.'.ext
  set multiplot layout 1,2 title 'The default scene over map sizes, 512x384 images ('.machine.')'
  set xlabel 'map size (texels per side, log)'
  set ylabel 'render time (ms)'
  plot for [v in 'default outside-1 first-person'] for [s in 'smooth columns'] 'views_scale.csv' \
         using (vs(s, v, 'maxmin') ? $2 : NaN):7 with linespoints lw 2 pt 7 \
         title v.', '.s.', maxmin', \
       for [v in 'outside-1'] for [s in 'smooth columns'] 'views_scale.csv' \
         using (vs(s, v, 'relief-16-6') ? $2 : NaN):7 with linespoints lw 1 dt 2 pt 6 \
         title v.', '.s.', relief-16-6'
  set ylabel 'iterations per camera ray in the volume'
  plot for [v in 'default outside-1 first-person'] for [s in 'smooth columns'] 'views_scale.csv' \
         using (vs(s, v, 'maxmin') ? $2 : NaN):9 with linespoints lw 2 pt 7 \
         title v.', '.s.', maxmin'
  unset multiplot
}
