#!/usr/bin/env bash
# The commands as a user runs them: normal use, outputs, and every bad input
# giving exit 1 with one clear line on stderr.
set -u
S=${1:?usage: test_cli.sh path/to/strata}
X=${EXRTOOL:?EXRTOOL must name the exrtool helper}
T=$(mktemp -d /tmp/strata-cli-XXXXXX)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 2
pass=0
failed=0

note_fail() { echo "FAIL: $*"; failed=$((failed + 1)); }

# ok CMD...: exit 0
ok() {
    if "$@" >out.txt 2>err.txt; then pass=$((pass + 1)); else note_fail "expected success: $* ($(cat err.txt))"; fi
}

# bad CMD...: exit 1, exactly one line on stderr, naming strata
bad() {
    "$@" >out.txt 2>err.txt
    local rc=$? lines
    lines=$(wc -l <err.txt)
    if [[ $rc -eq 1 && $lines -eq 1 ]] && grep -q '^strata' err.txt; then
        pass=$((pass + 1))
    else
        note_fail "expected one error line and exit 1: $* (rc=$rc, stderr: $(head -c 300 err.txt))"
    fi
}

# has PATTERN: the last command's stdout matches
has() { if grep -qE -- "$1" out.txt; then pass=$((pass + 1)); else note_fail "stdout lacks '$1': $(head -c 400 out.txt)"; fi; }
errhas() { if grep -qE -- "$1" err.txt; then pass=$((pass + 1)); else note_fail "stderr lacks '$1': $(cat err.txt)"; fi; }
check() { if eval "$1"; then pass=$((pass + 1)); else note_fail "$1"; fi; }

# ---- global ----
ok "$S" --help
has 'strata new'
check '! grep -q "^  strata.*--channel" out.txt' # the overview's synopses, not the option lists
ok "$S" -h
has 'strata bench soak'

# ---- help ----
# Every command's --help (and -h): its synopsis, what it does, and exactly
# the options of its table, each with its help; exit 0, on stdout, nothing
# else done. The lists are the tables' (cli/, bench/, editor/editor.c).
load="--depth-map --channel --normalize --raw-size"
declare -A opts=(
    [edit]="--replay --screenshot --save --quit --recover --brushes --window --autosave --surface $load --size"
    [new]="--scene --size -o --depth"
    [info]="$load --size"
    [pyramid]="--reduce -o --surface $load --size --gpu --backend"
    [trace]="--dir --start-height --grid --method --linear --binary --max-iter --compare --surface -o $load --size --gpu --backend"
    [export]="--height --normals-x --normals-y --layers --normals --half --tiff --units --shader $load --size --surface --backend"
    [sculpt]="--script --reduce --check --surface -o --pyramid-out --brushes --undo-cap $load --size --gpu --backend"
    [render]="-o --method --size --camera --look-at --samples --cost --light --view --surface --layer --level --linear --binary --four-channels --no-shadows $load --backend"
    [bench]="--quick -o --backend"
    [bench rebuild]="--size --radius -o --backend"
    [bench methods]="--size -o --backend"
    [bench views]="--size --sizes --image --quick -o --backend"
    [bench frames]="--map --view --surface -o --backend"
    [bench brushes]="--size --radius --seconds --brushes"
    [bench scale]="--size -o --no-compression --decode --threads"
    [bench soak]="--strokes --size --seed --backend"
)
# option_lines: the option names of the last --help, one a line
option_lines() { sed -n 's/^  \(-[^ ]*\).*/\1/p' out.txt | grep -vx -- '-h,'; }
for c in "${!opts[@]}"; do
    for h in --help -h; do
        ok "$S" $c $h
        name=$c
        [[ $c == edit ]] && name='\[edit\]'
        has "^usage: strata $name( |$)"
        check '[[ ! -s err.txt ]]'
        # exactly the table's options, in its order, and -h, --help
        if [[ "$(option_lines | tr '\n' ' ')" == "${opts[$c]} " ]]; then
            pass=$((pass + 1))
        else
            note_fail "strata $c $h lists '$(option_lines | tr '\n' ' ')', not the table's '${opts[$c]}'"
        fi
        has '^  -h, --help$'
    done
    # every option of cli/ and bench/ says what it does (the editor's table
    # is editor/editor.c's: its own options get their help there)
    if [[ $c != edit ]]; then
        bare=$(awk '/^  -/ { if (name != "") print name; name = $1; next }
                    /^      [^ ]/ { name = "" } END { if (name != "") print name }' out.txt)
        check '[[ -z "$bare" ]]' # an option without help: $bare
    fi
    check '! grep -q "strata trace" out.txt || [[ $c == trace ]]' # that command's help alone
done
# the commands that read no map say nothing of reading one
for c in new bench "bench scale" "bench soak"; do
    ok "$S" $c --help
    check '! grep -qE -- "--(channel|normalize|depth-map|raw-size)" out.txt'
    check '! grep -qi "imported" out.txt'
done
# ranges, choices and defaults come from the tables. about OPTION PATTERN:
# the last --help's text of OPTION, on one line, matches
about() {
    local text
    text=$(awk -v o="$1" '/^  -/ { on = $1 == o; next } on { printf "%s ", $0 }' out.txt |
           tr -s ' ')
    if grep -qE -- "$2" <<<"$text"; then pass=$((pass + 1)); else note_fail "$1's help lacks '$2': $text"; fi
}
ok "$S" new --help
about --size 'The map.s width and height, in texels \(required\)\. W and H in 1\.\.16384\. $'
about --scene 'One of: default, arches, weave, seams, single, empty, thin, random\. $'
about --depth 'Range: 0\.001\.\.1000000\. Default: the larger side / 8\. $'
about -o 'an \.exr file \(required\)\. $' # no default for an unset string
ok "$S" render --help
about --size 'W and H in 1\.\.8192\. Default: 512x512\.'
about --camera 'Default: 35,35, centred on the map from the distance that frames it whole\.'
about --light 'Default: 160,35\.'
about --method 'One of: maxmin, maxmin-paper, maxmin-naive, relief\. Default: maxmin\.'
about --level 'Range: 0\.\.15\. Default: 1\.'
about --no-shadows 'light\. $' # no default for a flag
ok "$S" trace --help
about --start-height 'Range: 0\.\.1\. Default: 1\.'
about --max-iter 'Range: 1\.\.16777216\. Default: 8192\.'
about --binary 'Range: 0\.\.64\. Default: 6\.'
ok "$S" pyramid --help
about --surface 'One of: smooth, columns\. Default: columns\.'
about --backend 'One of: osmesa, egl\. Default: \$STRATA_GL, else osmesa\.'
ok "$S" bench scale --help
about --size 'Up to 8 values, each in 16\.\.16384\. Default: 1024,2048,4096,8192\.'
about -o 'Default: bench\.'
ok "$S" help sculpt # strata help CMD is CMD --help
has '^usage: strata sculpt '
about --undo-cap 'in MiB.*Range: 0\.\.1048576\. Default: 512\.'
ok "$S" help bench frames
has '^usage: strata bench frames '
bad "$S" help frobnicate
# --help anywhere an option may stand stops the command; as a value it is one
ok "$S" new --scene default -h -o never.exr
check '[[ ! -e never.exr ]]'
ok "$S" new --size 8x8 --bogus --help -o never.exr
check '[[ ! -e never.exr ]]'
bad "$S" new --scene -h --size 8x8 -o never.exr
errhas "unknown scene|'-h'"
check '[[ ! -e never.exr ]]'
# the man page: strata --man, checked in as docs/strata.1
MAN="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/docs/strata.1"
ok "$S" --man
cp out.txt man.1
if cmp -s man.1 "$MAN"; then
    pass=$((pass + 1))
else
    note_fail "docs/strata.1 is out of date with the option tables: regenerate it with 'cmake --build BUILD --target man' (or 'strata --man > docs/strata.1') and commit it"
fi
ok "$S" help --man
check 'cmp -s out.txt man.1'
has '^\.TH STRATA 1 '
for sec in NAME SYNOPSIS DESCRIPTION COMMANDS OPTIONS ENVIRONMENT FILES "SEE ALSO"; do
    check "grep -qx '.SH $sec' man.1"
done
# each command's section names every option of its table
for c in "${!opts[@]}"; do
    sed -n "/^\.SS \"strata $c\"\$/,/^\.S[SH] /p" man.1 | sed 's/\\-/-/g' >sec.txt
    check '[[ -s sec.txt ]]' # a section for strata $c
    for o in ${opts[$c]}; do
        check "grep -qE -- '^\.B[IR]? \"$o[ \"\\\\]' sec.txt" # strata $c's $o
    done
done
if command -v groff >/dev/null; then
    check '[[ -z "$(groff -ww -z -man man.1 2>&1)" ]]' # renders without a warning
fi
# with no display, the editor renders its scene headlessly and says where
ok env -u DISPLAY -u WAYLAND_DISPLAY "$S" --quit
has 'no display: rendered the map headlessly to strata-view.png'
check '[[ -s strata-view.png ]]'
bad "$S" frobnicate
bad env -u DISPLAY "$S" --bogus

# ---- new ----
for sc in default arches weave seams single empty thin random; do
    ok "$S" new --scene $sc --size 67x45 -o $sc.exr
done
ok "$S" new --scene default --size 1x1 -o one.exr
ok "$S" new --scene seams --size 1x300 -o tall.exr
ok "$S" new --scene default --size 128x96 --depth 20 -o doc.exr
bad "$S" new --scene nosuch --size 8x8 -o x.exr
bad "$S" new --scene default --size 0x8 -o x.exr
bad "$S" new --scene default --size 20000x8 -o x.exr
bad "$S" new --scene default --size abc -o x.exr
bad "$S" new --scene default --size 8x8
bad "$S" new --scene default --size 8x8 -o x.png
bad "$S" new --scene default --size 8x8 -o no/such/dir/x.exr
bad "$S" new --scene default --size 8x8 -o x.exr --bogus
bad "$S" new --scene default --size
# an option that takes one value, given twice, is refused, not half-dropped
bad "$S" new --scene default --size 8x8 -o x.exr -o y.exr
errhas '-o given twice'
check '[[ ! -e x.exr && ! -e y.exr ]]'
bad "$S" export doc.exr --height a.png --height b.tga
errhas '--height given twice'
# the memory knob, where it is set, is a number of MiB
bad env STRATA_MEMORY_FREE_MIB=2G "$S" info doc.exr
errhas "STRATA_MEMORY_FREE_MIB='2G'"
ok env STRATA_MEMORY_FREE_MIB=4096 "$S" info doc.exr
check '[[ ! -e x.exr ]]'

# ---- info ----
ok "$S" info seams.exr
has '^size: 67x45$'
has '^levels: 8$'
has 'texels: 0-layer [0-9]+, 2-layer [0-9]+, 4-layer [0-9]+'
has 'level  1 +34x23 +[1-9]'
has '^memory: 4 channels a texel \(R, G, B, A\), 0\.0 MiB$'
ok "$S" info single.exr
has 'blocks: 1 \(a classic height field\)'
has '^memory: 1 channel a texel \(R\), 0\.0 MiB$'
ok "$S" info empty.exr
has 'texels: 0-layer 3015, 2-layer 0, 4-layer 0'
ok "$S" info doc.exr
has '^depth: 20 '
echo "garbage garbage garbage" >garbage.exr
: >empty-file.exr
head -c 300 doc.exr >truncated.exr
"$X" nan nan.exr
"$X" huge huge.exr
for f in missing.exr garbage.exr empty-file.exr truncated.exr nan.exr huge.exr; do
    bad "$S" info $f
done
bad "$S" info nan.exr
errhas 'NaN'
bad "$S" info missing.exr
errhas 'missing.exr'
bad "$S" info
bad "$S" info a.exr b.exr

# ---- import ----
ok "$S" export seams.exr --height seams16.png
ok "$S" info seams16.png
has '^size: 67x45$'
ok "$S" export seams.exr --height seams8.tga
ok "$S" info seams8.tga --depth-map
ok "$S" info seams.exr --depth-map
errhas "though a strata document holds heights"
echo "not a png" >bad.png
bad "$S" info bad.png
bad "$S" info doc.jpg
# every import says in one line how it read the file; a document says nothing
ok "$S" info seams16.png
errhas "^strata info: note: read 'seams16.png' \(PNG, 67x45, 16-bit RGBA\) as four layers R,G,B,A"
check '[[ $(wc -l <err.txt) -eq 1 ]]'
ok "$S" info seams.exr
check '[[ ! -s err.txt ]]'
# progress: nothing without a terminal, each stage's time with
# STRATA_PROGRESS=lines, and a failed stage says so
ok env STRATA_PROGRESS=lines "$S" info seams.exr
errhas '^strata info: reading seams.exr: [0-9.]+ s$'
errhas '^strata info: counting the inversions of the paper pyramid: [0-9.]+ s$'
# an output that cannot be written is refused before any work (no stage
# begins: the one line is the error)
for c in "render seams.exr -o nodir/x.png" "sculpt seams.exr --script /dev/null -o nodir/x.exr" \
         "new --scene default --size 64x64 -o nodir/x.exr"; do
    bad env STRATA_PROGRESS=lines "$S" $c
    errhas "cannot write 'nodir/x\.(png|exr)': No such file or directory"
done
ok env STRATA_PROGRESS=lines "$S" sculpt seams.exr --script /dev/null -o seams-p.exr
errhas '^strata sculpt: writing seams-p.exr: [0-9.]+ s$'
errhas '^strata sculpt: checking what was written: [0-9.]+ s$'
check 'cmp -s seams.exr seams-p.exr'
ok env STRATA_PROGRESS=off "$S" info seams.exr
check '[[ ! -s err.txt ]]'
head -c 300 seams.exr >cut.exr
STRATA_PROGRESS=lines "$S" info cut.exr >out.txt 2>err.txt
check "[[ $? -eq 1 ]]"
errhas '^strata info: reading cut.exr: failed after [0-9.]+ s$'
errhas '^strata info: cannot read'
# --channel: one channel as a single height field
ok "$S" info seams.exr --channel G
errhas 'from channel G'
has '^blocks: 1 \(a classic height field\)$'
has '^memory: 1 channel a texel \(R\), [0-9.]+ MiB$'
bad "$S" info seams.exr --channel Q
errhas 'no channel Q \(it has A, B, G, R\)'
ok "$S" export seams.exr --layers lay
ok "$S" export seams.exr --layers laydir/lay
check '[[ -f laydir/lay_layer0.png ]] && cmp -s laydir/lay_layer0.png lay_layer0.png'
# no export file written twice, or over the map it is made from
cp seams.exr victim.exr
cp seams.exr victim-before.exr
ln -sf victim.exr victim-link.exr
bad "$S" export victim.exr --height victim.exr
errhas "is the input map"
bad "$S" export victim.exr --height victim-link.exr
bad "$S" export seams.exr --height twice.exr --normals-x twice.exr
errhas "--height and --normals-x both name 'twice.exr'"
check 'cmp -s victim.exr victim-before.exr && [[ ! -e twice.exr ]]'
ok "$S" info lay_layer0.png
errhas '16-bit grey\) as one height field$'
bad "$S" info lay_layer0.png --channel A
errhas 'it has channels Y'
# a height map in metres: refused with its range, then normalized, kept and given back
ok "$X" metres dem-m.exr 40 30 -120 2400
bad "$S" info dem-m.exr
errhas 'heights span \[-120, 2400\], outside \[0,1\] \(--normalize'
ok "$S" info dem-m.exr --normalize
errhas 'normalized \[-120, 2400\] onto \[0,1\]'
has '^source units: height 0 is -120, height 1 is 2400$'
: >nothing.txt
ok "$S" sculpt dem-m.exr --normalize --script nothing.txt -o dem-doc.exr
ok "$S" info dem-doc.exr
has '^source units: height 0 is -120, height 1 is 2400$'
ok "$S" export dem-doc.exr --height back-m.exr --units source
ok "$X" near dem-m.exr Y back-m.exr R 0.0002
# an EXR in source units says so (strataSourceValues): it reopens without
# --normalize, in its units, and a height field in R, G, B, A is called one
ok "$S" info back-m.exr
has '^source units: height 0 is -120, height 1 is 2400$'
errhas 'as one height field \(R; G, B and A empty\); from its source units, \[-120, 2400\] onto \[0,1\]'
ok "$S" export back-m.exr --height back-m2.exr --units source
ok "$X" near back-m.exr R back-m2.exr R 0.0002
# a float source into a format of whole codes rounds: said, and by how much
ok "$X" metres dem-f.exr 40 30 100.3 600.7
ok "$S" export dem-f.exr --normalize --units source --height dem-f.png
errhas "'dem-f.png' stores whole source units: values were rounded by up to 0\.[0-9]+"
# whole codes in, whole codes out: nothing rounded, nothing said
ok "$S" export dem-f.png --normalize --units source --height dem-f-back.tif --tiff uint16
check '! grep -q "rounded" err.txt'
ok "$S" export dem-f.exr --normalize --units source --layers lay-f
errhas "'lay-f_layerN.png' store whole source units: values were rounded by up to 0\.[0-9]+"
ok "$S" export dem-f.exr --normalize --units source --height dem-f16.exr
check '! grep -q "rounded" err.txt'
ok "$X" near dem-f.exr Y dem-f16.exr R 0.0001
# a GeoTIFF DEM: its tags kept through the document into TIFF exports, and
# float32 metres back as float32 metres
ok "$X" metres dem-geo.tif 41 29 100.3 600.7
ok "$X" geotags dem-geo.tif
cp out.txt tags-in.txt
check '[[ $(wc -l <tags-in.txt) -eq 3 ]]'
ok "$S" info dem-geo.tif --normalize
has '^GeoTIFF tags: ModelTiepoint, ModelPixelScale, GeoKeyDirectory \(kept'
errhas 'GeoTIFF tags ModelTiepoint, ModelPixelScale, GeoKeyDirectory kept with the map'
ok "$S" sculpt dem-geo.tif --normalize --script nothing.txt -o dem-geo.exr
ok "$X" geotags dem-geo.exr
check 'cmp -s out.txt tags-in.txt'
ok "$S" export dem-geo.exr --height dem-out.tif --units source
check '! grep -q "rounded" err.txt'
ok "$X" near dem-geo.tif Y dem-out.tif Y 0.0001
ok "$X" geotags dem-out.tif
check 'cmp -s out.txt tags-in.txt'
ok "$S" export dem-geo.exr --height dem-out16.tif --tiff uint16 --units source
errhas "'dem-out16.tif' stores whole source units: values were rounded by up to 0\.[0-9]+"
ok "$S" info dem-out16.tif --normalize
has '^source units: height 0 is 100, height 1 is 601$'
ok "$X" geotags dem-out16.tif
check 'cmp -s out.txt tags-in.txt'
bad "$S" export dem-geo.exr --height x.png --tiff uint16
errhas '--tiff applies to the height and normal maps written as .tif'
bad "$S" export dem-geo.exr --height x.tif --tiff int8
ok "$S" export single.exr --height plain.tif
ok "$X" geotags plain.tif
check '[[ ! -s out.txt ]]'
ok "$S" info dem-m.exr --normalize --depth-map
has '^source units: height 0 is 2400, height 1 is -120$'
bad "$S" export seams.exr --height x.exr --units source
errhas 'keeps none'
bad "$S" export dem-doc.exr --height x.png --units source
errhas 'they span \[-120, 2400\], and the file stores 0 to 65535'
bad "$S" export seams.exr --height x.exr --units metres
# RAW16: written, read back square or with its size, on every command
ok "$S" export single.exr --height s.r16
check '[[ $(stat -c %s s.r16) -eq $((67 * 45 * 2)) ]]'
bad "$S" info s.r16
errhas 'give its size with --size WxH'
ok "$S" info s.r16 --size 67x45
has '^size: 67x45$'
ok "$S" export s.r16 --size 67x45 --height s2.raw
check 'cmp -s s.r16 s2.raw'
ok "$S" render s.r16 --raw-size 67x45 --size 64x48 -o s16.png
bad "$S" info s.r16 --size 45x45
errhas 'a 45x45 RAW16 map is 4050'
ok "$S" export seams.exr --height seams.raw
errhas 'top surface; [0-9]+ texels have more layers'
ok "$S" new --scene default --size 64x64 -o sq.exr
ok "$S" export sq.exr --height sq.r16
ok "$S" info sq.r16
has '^size: 64x64$'
# broken files of every format: one line, exit 1
head -c 300 seams16.png >cut.png
head -c 2000 seams8.tga >cut.tga
head -c 100 sq.r16 >cut.r16
printf 'II*\0\010\0\0\0' >cut.tif
printf 'BM\0\0' >cut.bmp
printf '\377\330\377\331' >empty.jpg
for f in cut.png cut.tga cut.r16 cut.tif cut.bmp empty.jpg; do
    bad "$S" info $f
done

# ---- pyramid ----
ok "$S" pyramid seams.exr -o pyr
check '[[ -f pyr/level_00.exr && -f pyr/level_07.exr && ! -e pyr/level_08.exr ]]'
ok "$X" size pyr/level_01.exr
has '^34x23 A B G R$'
ok "$X" size pyr/level_07.exr
has '^1x1 '
ok "$S" pyramid seams.exr --reduce paper -o pyrp
check '! cmp -s pyr/level_03.exr pyrp/level_03.exr'
check 'cmp -s pyr/level_00.exr pyrp/level_00.exr'
bad "$S" pyramid seams.exr --reduce best -o pyr
bad "$S" pyramid seams.exr
bad "$S" pyramid garbage.exr -o pyr
touch afile
bad "$S" pyramid seams.exr -o afile/sub
ok "$S" pyramid seams.exr --gpu -o gpyr
check 'for f in pyr/*.exr; do cmp -s "$f" "g$f" || exit 1; done'
# Mesa's EGL driver leaks a little inside a module it unloads at eglTerminate,
# where no suppression can name it: leak checking is off for this one run.
ok env ASAN_OPTIONS=detect_leaks=0 "$S" pyramid seams.exr --gpu --reduce paper --backend egl -o gpyrp
check 'for f in pyrp/*.exr; do cmp -s "$f" "g$f" || exit 1; done'
bad "$S" pyramid seams.exr --gpu --backend vulkan -o gpyr
errhas "unknown GL backend 'vulkan'"
STRATA_GL=nope "$S" pyramid seams.exr --gpu -o gpyr >out.txt 2>err.txt
check '[[ $? -eq 1 ]] && grep -q "unknown GL backend" err.txt'


# ---- trace ----
ok "$S" trace seams.exr --dir 1,0.3,-0.2 --grid 32x16 -o hits.exr
has 'method maxmin, smooth surface: 512 rays'
ok "$X" size hits.exr
has '^32x16 A B G R$'
for sf in smooth columns; do
    for m in maxmin maxmin-paper maxmin-naive relief exact; do
        ok "$S" trace seams.exr --dir 1,0.3,-0.2 --grid 32x16 --method $m --surface $sf --compare -o hits-$m.exr
        has "method $m, $sf surface: 512 rays"
    done
    ok "$S" trace seams.exr --dir 1,0.3,-0.02 --grid 32x16 --surface $sf --compare -o hits.exr
    has 'against exact: 100.000% agree'
done
# the smooth model is another surface: the hits differ from the columns'
ok "$S" trace default.exr --dir 0.8,0.6,-0.1 --grid 32x32 -o hs.exr
ok "$S" trace default.exr --dir 0.8,0.6,-0.1 --grid 32x32 --surface columns -o hc.exr
check '! "$X" same hs.exr hc.exr >/dev/null'
bad "$S" trace seams.exr --dir 1,0.3,-0.2 --grid 8x8 --surface voxels -o h.exr
errhas "smooth or columns"
ok "$S" trace seams.exr --dir 1,0.3,-0.2 --grid 32x16 --method maxmin --compare -o hits.exr
has 'against exact: 100.000% agree'
ok "$S" trace seams.exr --dir 1,0.3,-0.2 --grid 32x16 --method relief --linear 8 --binary 4 -o r.exr
# a ray straight down at the centre of texel (0,0) hits the top of its column
ok "$S" trace single.exr --dir 0,0,-1 --grid 67x45 --method exact -o down.exr
ok "$X" pixel down.exr 0 0
has 'G=0.5 R=0.5 '
has 'A=1 '
# the same hits from the exact walk and maxmin
ok "$S" trace arches.exr --dir -0.7,0.4,-0.1 --grid 20x20 --method exact -o e.exr
ok "$S" trace arches.exr --dir -0.7,0.4,-0.1 --grid 20x20 --method maxmin -o m.exr
ok "$X" pixel e.exr 7 9
cp out.txt e.txt
ok "$X" pixel m.exr 7 9
check "paste -d' ' e.txt out.txt | awk '{ for (i = 2; i <= 4; i++) { split(\$i, a, \"=\"); split(\$(i + 4), b, \"=\");
       d = a[2] - b[2]; if (d < -1e-4 || d > 1e-4 || a[2] == -1) exit 1 } }'"
# a ray through empty space misses: -1
ok "$S" trace empty.exr --dir 1,1,-0.5 --grid 4x4 -o miss.exr
ok "$X" pixel miss.exr 2 2
has 'B=-1 G=-1 R=-1'
bad "$S" trace seams.exr --dir 0,0,0 --grid 8x8 -o h.exr
errhas "no direction"
for d in "1,2" "a,b,c" "nan,0,-1" "1,0,-inf" ""; do
    bad "$S" trace seams.exr --dir "$d" --grid 8x8 -o h.exr
done
# any direction, from any start height: rays that rise, stay level or
# descend from inside the volume are searched on the pyramid, and agree with
# the exact walk on every scene, both models, CPU and GPU
for sc in seams arches default weave single; do
    for sf in smooth columns; do
        for ds in "0.7,0.4,0.05 0.1" "-0.3137,1,0 0.4519" "0.2,-1,1.2 0" "1,0.2,-0.03 0.6" "0,0,1 0.3"; do
            set -- $ds
            ok "$S" trace $sc.exr --dir $1 --start-height $2 --grid 24x20 --surface $sf --compare -o up.exr
            has 'against exact: 100.000% agree'
            has 'capped 0'
        done
    done
done
ok "$S" trace arches.exr --dir 0.7,0.4,0.05 --start-height 0.2 --grid 24x20 --gpu --compare -o up.exr
has 'against the CPU maxmin: hits agree on 100.000%, iterations equal on 100.000%'
has 'against exact: 100.000% agree'
# from the floor straight up, inside the height field's column: a hit where
# it starts; level above everything: a miss
ok "$S" trace single.exr --dir 0,0,1 --start-height 0 --grid 67x45 --surface columns -o up.exr
ok "$X" pixel up.exr 0 0
has 'B=0 G=0.5 R=0.5 '
ok "$S" trace single.exr --dir 1,0.5,0 --start-height 1 --grid 8x8 -o up.exr
ok "$X" pixel up.exr 3 3
has 'B=-1 G=-1 R=-1'
for s in 1.5 -0.1 x ""; do
    bad "$S" trace seams.exr --dir 1,0,0 --start-height "$s" --grid 8x8 -o h.exr
done
for g in "0x4" "5" "4x" "20000x1" "-3x3"; do
    bad "$S" trace seams.exr --dir 1,0,-1 --grid "$g" -o h.exr
done
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 --method best -o h.exr
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 --linear 8 -o h.exr
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 --method relief --linear 0 -o h.exr
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 -o no/such/h.exr
bad "$S" trace seams.exr --dir 1,0,-1 -o h.exr
bad "$S" trace truncated.exr --dir 1,0,-1 --grid 8x8 -o h.exr
# the hits file is an EXR, and never written over the map it traces
bad "$S" trace victim.exr --dir 1,0,-1 --grid 8x8 -o victim.exr
errhas "is the input 'victim.exr'"
bad "$S" trace victim.exr --dir 1,0,-1 --grid 8x8 -o victim-link.exr
check 'cmp -s victim.exr victim-before.exr'
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 -o h.png
errhas "the hits file is an .exr file"
check '[[ ! -e h.png ]]'
ok "$S" trace seams.exr --dir 1,0.3,-0.02 --grid 48x32 --gpu --compare -o gh.exr
has 'against the CPU maxmin: hits agree on 100.000%, iterations equal on 100.000%'
ok "$S" trace seams.exr --dir 1,0.3,-0.02 --grid 48x32 --gpu --method relief --linear 12 --binary 3 -o gh.exr
bad "$S" trace seams.exr --dir 1,0,-1 --grid 8x8 --gpu --method exact -o h.exr

# ---- every writer of a command, round-tripped: random maps of odd sizes ----
# `sculpt -o` with an empty script, the pyramid dump's level 0, and the height
# export (float and half) must hold the map's values bit for bit.
: >empty.strokes
rt_bad=0
for seed in $(seq 1 60); do
    w=$(( (seed * 37) % 64 + 1 )); h=$(( (seed * 53) % 64 + 1 ))
    "$X" random rt.exr $w $h $seed || { rt_bad=$((rt_bad + 1)); continue; }
    "$S" sculpt rt.exr --script empty.strokes -o rt-out.exr >/dev/null 2>&1 &&
        "$X" same rt.exr rt-out.exr >/dev/null || { echo "sculpt -o $w x $h seed $seed"; rt_bad=$((rt_bad + 1)); }
    "$S" pyramid rt.exr --reduce $([[ $((seed % 2)) -eq 0 ]] && echo gap || echo paper) -o rt-pyr >/dev/null 2>&1 &&
        "$X" same rt.exr rt-pyr/level_00.exr >/dev/null || { echo "pyramid $w x $h seed $seed"; rt_bad=$((rt_bad + 1)); }
    "$S" export rt.exr --height rt-h.exr >/dev/null 2>&1 &&
        "$X" same rt.exr rt-h.exr >/dev/null || { echo "export $w x $h seed $seed"; rt_bad=$((rt_bad + 1)); }
    "$S" export rt.exr --height rt-half.exr --half >/dev/null 2>&1 &&
        "$X" same rt.exr rt-half.exr half >/dev/null || { echo "export --half $w x $h seed $seed"; rt_bad=$((rt_bad + 1)); }
    rm -rf rt-pyr
done
check '[[ $rt_bad -eq 0 ]]'

# ---- export ----
ok "$S" export doc.exr --height h.exr --normals-x nx.exr --normals-y ny.exr
has '^wrote h.exr$'
has '^wrote ny.exr$'
ok "$X" size nx.exr
has '^128x96 A B G R$'
ok "$S" export doc.exr --normals-y ny-dx.exr --normals dx
# the two conventions differ only in the sign of y
ok "$X" pixel ny.exr 40 70
gl=$(grep -o 'R=[^ ]*' out.txt | cut -d= -f2)
ok "$X" pixel ny-dx.exr 40 70
dx=$(grep -o 'R=[^ ]*' out.txt | cut -d= -f2)
check "awk -v a='$gl' -v b='$dx' 'BEGIN { exit !(a == -b && a != 0) }'"
ok "$X" pixel h.exr 50 20
cp out.txt h.txt
ok "$X" pixel doc.exr 50 20
cp out.txt doc.txt
ok cmp h.txt doc.txt
ok "$S" export doc.exr --height h.png --normals-x nx.png --normals-y ny.tga
errhas 'ny.tga.*8 bits'
ok "$S" export doc.exr --height half.exr --half
errhas 'half floats'
bad "$S" export doc.exr --height half.png --half
errhas "applies to the height and normal maps written as EXR"
bad "$S" export doc.exr --layers ''
bad "$S" export doc.exr --layers somedir/
check '[[ ! -e _layer0.png && ! -e somedir ]]'
ok "$S" info doc.exr --size 30x20
errhas "a RAW16 size .* does not apply to 'doc.exr'"
STRATA_PROGRESS=bogus "$S" info doc.exr >out.txt 2>err.txt
check '[[ $? -eq 0 ]] && grep -q "STRATA_PROGRESS=bogus is not" err.txt'
mkdir -p a-folder
bad "$S" sculpt doc.exr --script a-folder -o never.exr
errhas "Is a directory"
ok "$S" export doc.exr --layers lay
has 'lay_layer3_normal.png: 4 surfaces'
check '[[ -f lay_layer0.png && -f lay_layer3_normal.png ]]'
# a classic height field: its one surface (the bottom is the floor), and a grey PNG16
ok "$S" export single.exr --layers one --height one-h.png
has 'one_layer0_normal.png: 1 surface,'
check '[[ -f one_layer0.png && ! -e one_layer1.png ]]'
ok "$S" info one-h.png
errhas '16-bit grey\) as one height field$'
ok "$S" new --scene empty --size 8x8 -o nothing.exr
ok "$S" export nothing.exr --layers none
has 'the map is empty'
# a failure says one line, even after an import's note
bad "$S" export seams16.png --height x.exr --units source
# a RAW16 height that is not square says the --raw-size that reads it back
ok "$S" new --scene default --size 40x20 -o ns.exr
ok "$S" export ns.exr --height ns.r16
errhas "note: 'ns.r16' is 40x20, which RAW16 does not record: read it back with --raw-size 40x20"
ok "$S" info ns.r16 --raw-size 40x20
has 'size: 40x20'
ok "$S" export one.exr --height one.r16
check '! grep -q "raw-size" err.txt'
# the engine export: shader, textures, uniforms, README
ok "$S" export doc.exr --shader glsl eng
has 'wrote the smooth relief material'
check '[[ -s eng/strata_material.frag && -s eng/strata_material.vert && -s eng/strata_relief.frag && -s eng/strata_relief.vert && -s eng/strata_atlas.exr && -s eng/strata_leaf.exr && -s eng/README.md ]]'
check 'grep -q "^#version 330 core$" eng/strata_relief.frag && grep -q "^int u_levels 8$" eng/strata_relief.uniforms'
ok "$S" export doc.exr --shader glsl engc --surface columns --height engc-h.exr
# the column model computes its normals where rays hit: no normal maps to bind
check '[[ -s engc/strata_atlas.exr && ! -e engc/strata_nx.exr && ! -e engc/strata_leaf.exr && -s engc-h.exr ]]'
check '! grep -q "u_nx" engc/strata_relief.uniforms engc/strata_relief.frag'
# a file of the export's names that no export wrote is never replaced (nor
# is anything else written then); what an export wrote, the next replaces
mkdir -p engu && echo "my notes" >engu/README.md
bad "$S" export doc.exr --shader glsl engu --height engu-h.exr
errhas "engu/README.md' is there and no export wrote it"
check '[[ $(cat engu/README.md) == "my notes" && ! -e engu/strata_atlas.exr && ! -e engu-h.exr ]]'
ok "$S" export doc.exr --shader glsl eng --surface columns
ok "$S" export doc.exr --shader glsl eng
check 'grep -q "^README.md [0-9a-f]\{16\}$" eng/strata_export.list'
bad "$S" export doc.exr --shader hlsl eng
errhas "unknown kind 'hlsl' .expected glsl or godot."
# the Godot project: its files, and none of another output's over them
ok "$S" export doc.exr --shader godot engg
has 'wrote a Godot 3 project of the smooth relief to engg/'
check '[[ -s engg/project.godot && -s engg/strata_relief.tscn && -s engg/strata_relief.gd && -s engg/strata_view.tscn && -s engg/strata_view.gd && -s engg/strata_relief.shader && -s engg/strata_atlas.f32 && -s engg/strata_leaf.f32 ]]'
# a GLSL export into the same folder leaves the Godot files the exports' own
ok "$S" export doc.exr --shader glsl engg
ok "$S" export doc.exr --shader godot engg
# a file the user changed since an export wrote it is never replaced; a
# project.godot there stays as it is
echo "# mine" >>engg/strata_view.tscn
echo "; mine" >>engg/project.godot
bad "$S" export doc.exr --shader godot engg
errhas "engg/strata_view.tscn' has changed since an export wrote it"
check 'grep -q "^# mine" engg/strata_view.tscn'
head -n -1 engg/strata_view.tscn >engg/v && mv engg/v engg/strata_view.tscn
ok "$S" export doc.exr --shader godot engg
check 'grep -q "^; mine" engg/project.godot'
check 'grep -q "^shader_type spatial;" engg/strata_relief.shader && ! grep -q "^#" engg/strata_relief.shader'
# a disk that fills half-way through an export into a folder that is
# there: one error line, and a folder the next export (given room) writes
# again (a small tmpfs; root may mount one)
mkdir -p fullx
if [[ $(id -u) -eq 0 ]] && mount -t tmpfs -o size=300k tmpfs fullx 2>/dev/null; then
    mkdir fullx/eng
    bad "$S" export doc.exr --shader godot fullx/eng
    errhas "^strata export: cannot write 'fullx/eng/strata_.*': No space left on device$"
    check '[[ $(wc -l <err.txt) -eq 1 ]]'
    mount -o remount,size=16m fullx
    ok "$S" export doc.exr --shader godot fullx/eng
    check '[[ -s fullx/eng/strata_leaf.f32 && -s fullx/eng/strata_relief.shader ]]'
    umount fullx
else
    echo "note: skipped the full-disk export: no tmpfs could be mounted here"
fi
bad "$S" export doc.exr --shader godot engg --height engg/strata_atlas.f32
errhas "is a file --shader writes"
bad "$S" export doc.exr --shader glsl
bad "$S" export doc.exr --shader glsl eng --shader glsl eng2
bad "$S" export doc.exr --shader glsl afile/sub
errhas "^strata export: --shader: cannot create the folder 'afile/sub': 'afile' is not a folder$"
# no file of the shader written over by another output, nor the map by the
# shader, and nothing written when another output cannot be
bad "$S" export doc.exr --shader glsl engw/ --height engw/strata_atlas.exr
errhas "is a file --shader writes"
mkdir -p engm && cp doc.exr engm/strata_leaf.exr
bad "$S" export engm/strata_leaf.exr --shader glsl engm
errhas "would write over the input map"
check 'cmp -s engm/strata_leaf.exr doc.exr'
bad "$S" export doc.exr --shader glsl engx --height no/such/h.exr
check '[[ ! -e engx && ! -e engw ]]'
# textures that do not fit: nothing written, no folder made, not even the
# height file asked for beside the shader
bad env STRATA_MEMORY_FREE_MIB=0 "$S" export doc.exr --height engn-h.exr --shader glsl engn
errhas 'is free'
check '[[ ! -e engn && ! -e engn-h.exr ]]'
bad "$S" export doc.exr
bad "$S" export doc.exr --height h.bmp
bad "$S" export doc.exr --normals up --height h.exr
bad "$S" export doc.exr --height no/such/h.exr
cp h.exr h-before.exr
bad "$S" export garbage.exr --height h.exr
check 'cmp -s h.exr h-before.exr'

# ---- the floor: ground in renders, picked, sculpted from nothing ----
ok "$S" new --scene empty --size 48x48 -o void.exr
printf 'stroke raise radius=8 strength=0.4 : 10,10 38,38\n' >grow.txt
ok "$S" sculpt void.exr --script grow.txt --check -o grown.exr
ok "$S" info grown.exr
has '^texels: 0-layer [0-9]+, 2-layer [1-9][0-9]*, 4-layer 0$'
printf 'stroke lower radius=8 : 10,10 38,38\n' >dig.txt
ok "$S" sculpt void.exr --script dig.txt -o dug.exr
ok "$S" info dug.exr
has '^texels: 0-layer 2304, 2-layer 0, 4-layer 0$'
ok "$S" render void.exr -o void.png --camera 0,89.9,0.8
has '0.0% of pixels on solid, 100.0% on the floor'
ok "$S" render void.exr -o void-trace.png
ok "$S" trace void.exr --dir 0.3,0.2,-1 --grid 8x8 -o void-hits.exr
has '0 hits'

# ---- render ----
# the PNG's alpha: 255 on relief, 128 on the floor, 0 elsewhere, in the
# shares the render says
ok "$S" new --scene random --size 64x64 -o rnd.exr
ok "$S" render rnd.exr -o rnd.png --size 64x48
read -r a_solid a_floor a_sky a_other <<<"$("$X" pngalpha rnd.png)"
check '[[ $a_solid -gt 0 && $a_floor -gt 0 && $a_sky -gt 0 && $a_other -eq 0 ]]'
has "$(awk -v s="$a_solid" -v f="$a_floor" 'BEGIN { printf "%.1f%% of pixels on solid, %.1f%% on the floor", 100 * s / 3072, 100 * f / 3072 }')"
ok "$S" render doc.exr -o shot.png --size 64x48
has 'wrote shot.png: 64x48, method maxmin'
check '[[ $(head -c 8 shot.png | od -An -tx1 | tr -d " ") == 89504e470d0a1a0a ]]'
# samples: one is the render through the pixels' centres; more average
# exact rays spread over each pixel, and say so
ok "$S" render doc.exr -o shot1.png --size 64x48 --samples 1
check '[[ $("$X" pngdiff shot.png shot1.png 0) -eq 0 ]]'
ok "$S" render doc.exr -o shot4.png --size 64x48 --samples 4
has ', 4 samples a pixel, '
check '[[ $("$X" pngdiff shot.png shot4.png 0) -gt 0 ]]'
bad "$S" render doc.exr -o never.png --samples 0
bad "$S" render doc.exr -o never.png --samples 65
for v in shaded iterations inversions layers height; do
    ok "$S" render seams.exr -o v-$v.png --size 40x40 --view $v --method maxmin-paper --camera 10,60,1.5
done
ok "$S" render seams.exr -o relief.png --size 40x40 --method relief --linear 16 --binary 4 --no-shadows --light 10,80
bad "$S" render seams.exr -o x.png --method exact
check '! grep -q "exact" <<<"$(sed "s/.exact. is not//" err.txt)"'
bad "$S" render seams.exr -o x.png --linear 5
errhas "apply to --method relief only"
ok "$S" render seams.exr -o hl.png --size 40x40 --view height --layer 2
bad "$S" render seams.exr -o x.png --view height --layer 5
bad "$S" render seams.exr -o x.png --view xray
bad "$S" render seams.exr -o x.png --camera 0,95,1
bad "$S" render seams.exr -o x.png --light 0,-5
bad "$S" render seams.exr -o x.png --view inversions --level 12
# a level or a surface for a view that shows neither is a mistake, said
bad "$S" render seams.exr -o x.png --level 2
errhas "^strata render: --level applies to --view inversions only$"
bad "$S" render seams.exr -o x.png --view inversions --layer 1
errhas "^strata render: --layer applies to --view height only$"
bad "$S" render seams.exr -o x.jpg
bad "$S" render seams.exr -o no/such/x.png
bad "$S" render garbage.exr -o x.png
check '[[ ! -e x.png ]]'

# shaders from disk (STRATA_SHADER_DIR), and a broken one
if [[ -n ${SHADERS:-} ]]; then
    ok env STRATA_SHADER_DIR="$SHADERS" "$S" render seams.exr -o disk.png --size 32x32
    mkdir -p broken-shaders
    cp "$SHADERS"/* broken-shaders/
    echo "this is not GLSL;" >>broken-shaders/render.frag
    bad env STRATA_SHADER_DIR="$T/broken-shaders" "$S" render seams.exr -o broken.png --size 32x32
    errhas 'shader pages.glsl\+search.glsl\+normals.glsl\+render.frag does not compile: .+'
    bad env STRATA_SHADER_DIR="$T/nowhere" "$S" render seams.exr -o broken.png --size 32x32
    errhas 'cannot read shader'
fi

# ---- sculpt ----
cat >good.strokes <<'STROKES'
# a tunnel through the ground, a bridge over it, and some surface work
stroke carve height=0.1 radius=5 : 3,3 60,40
stroke add height=0.6 radius=4 : 5,40 60,5
stroke raise layer=0 strength=0.2 : 30,20 40,25
undo
redo
stroke smooth : 10,10 50,30
stroke set height=0.9 layer=2 : 33,22
undo
STROKES
# a bad value says what the key takes; one step is "1 step"
echo "stroke raise strength=2 : 10,10" >strong.strokes
bad "$S" sculpt seams.exr --script strong.strokes -o x.exr
errhas "bad value '2' for strength \(0\.\.1\)"
# a stroke with every point off the map warns (a script for another size)
echo "stroke raise radius=4 : -20,10 -5,10" >off.strokes
ok "$S" sculpt seams.exr --script off.strokes -o off.exr
errhas 'warning: off.strokes: line 1: every point of the stroke lies outside the 67x45 map'
echo "stroke raise radius=4 : 10,10" >one.strokes
ok "$S" sculpt seams.exr --script one.strokes -o one-step.exr
has '^undo history: 1 step, '
# a headless editor's --save says so, as the window's does
env -u DISPLAY -u WAYLAND_DISPLAY "$S" edit seams.exr --replay one.strokes --save edited.exr --quit \
    >out.txt 2>err.txt
check '[[ $? -eq 0 ]] && grep -q "saved edited.exr" out.txt && "$X" same edited.exr one-step.exr'
ok "$S" sculpt seams.exr --script good.strokes --check -o sculpted.exr --pyramid-out spyr
has '^strokes 5, dabs [0-9]+, dirty tiles [0-9]+, texels reduced [0-9]+, gaps closed [0-9]+, undo 2, redo 1$'
has 'check: the incremental columns gap pyramid equalled a full rebuild'
ok "$S" pyramid sculpted.exr -o fpyr
check 'for f in fpyr/*.exr; do cmp -s "$f" "spyr/${f#fpyr/}" || exit 1; done'
ok "$S" sculpt seams.exr --script good.strokes --reduce paper --check -o sculpted-paper.exr --pyramid-out sppyr
ok "$S" pyramid sculpted.exr --reduce paper -o fppyr
check 'for f in fppyr/*.exr; do cmp -s "$f" "sppyr/${f#fppyr/}" || exit 1; done'
check 'cmp -s sculpted.exr sculpted-paper.exr'
# the smooth model's pyramid: footprint bounds at level 0 (computed from the
# map on the CPU, read back with --gpu), the levels above kept incrementally
for red in gap paper; do
    ok "$S" sculpt seams.exr --script good.strokes --surface smooth --reduce $red --check -o ss.exr --pyramid-out sspyr-$red
    has "check: the incremental smooth $red pyramid equalled a full rebuild"
    ok "$S" pyramid sculpted.exr --surface smooth --reduce $red -o fspyr-$red
    check "for f in fspyr-$red/*.exr; do cmp -s \"\$f\" \"sspyr-$red/\${f#fspyr-$red/}\" || exit 1; done"
done
check '! cmp -s fspyr-gap/level_00.exr fpyr/level_00.exr'
# a script without strokes builds no pyramid until --pyramid-out asks for
# it: then the same files as `pyramid`, on the CPU and read back from the GPU
: >none.strokes
ok env STRATA_PROGRESS=lines "$S" sculpt seams.exr --script none.strokes -o none.exr
check '! grep -q "building the" err.txt'
for g in "" --gpu; do
    ok "$S" sculpt seams.exr --script none.strokes $g --surface smooth -o none.exr --pyramid-out npyr$g
    ok "$S" pyramid seams.exr --surface smooth -o nfpyr
    check "for f in nfpyr/*.exr; do cmp -s \"\$f\" \"npyr$g/\${f#nfpyr/}\" || exit 1; done"
done
check 'cmp -s ss.exr sculpted.exr'
bad "$S" pyramid sculpted.exr --surface bumpy -o never
ok "$S" info sculpted.exr
check '! cmp -s sculpted.exr seams.exr'
printf 'stroke raise : 1,1\nstroke raise : 2,2\nstroke raise strength=7 : 3,3\n' >bad.strokes
bad "$S" sculpt seams.exr --script bad.strokes -o never.exr
errhas 'line 3'
check '[[ ! -e never.exr ]]'
printf 'stroke nosuch : 1,1\n' >bad2.strokes
bad "$S" sculpt seams.exr --script bad2.strokes -o never.exr
errhas "no brush preset named 'nosuch'"
# undo lines with nothing to undo (the cap dropped the step) are said, once
printf 'stroke add radius=100 : 100,100 150,150\nundo\nundo\nredo\n' >idle.strokes
ok "$S" sculpt seams.exr --script idle.strokes --undo-cap 0 -o idle.exr
errhas "3 undo or redo lines had nothing to undo or redo \\(the first: line 2\\); the undo cap dropped"
# a stroke that lifts a height field's bottom widens it to one block, and
# its undo narrows it again; the redo widens it back
ok "$S" new --scene single --size 40x30 -o hf.exr
printf 'stroke raise layer=1 radius=5 height=0.9 : 20,15\n' >lift.strokes
ok "$S" sculpt hf.exr --script lift.strokes -o lifted.exr
has '^map: 2 channels a texel, '
printf 'stroke raise layer=1 radius=5 height=0.9 : 20,15\nundo\n' >lift-undo.strokes
ok "$S" sculpt hf.exr --script lift-undo.strokes -o unlifted.exr
has '^map: 1 channel a texel, '
printf 'stroke raise layer=1 radius=5 height=0.9 : 20,15\nundo\nredo\n' >lift-redo.strokes
ok "$S" sculpt hf.exr --script lift-redo.strokes -o relifted.exr
has '^map: 2 channels a texel, '
check '"$X" same lifted.exr relifted.exr'
printf 'stroke raise : 10,10\nundo\n' >redoable.strokes
ok "$S" sculpt seams.exr --script redoable.strokes -o redoable.exr
has "undo history: 0 steps and 1 to redo"
check '! grep -q "nothing to undo" err.txt'
bad "$S" sculpt seams.exr --script missing.strokes -o never.exr
bad "$S" sculpt missing.exr --script good.strokes -o never.exr
bad "$S" sculpt seams.exr --script good.strokes -o never.png
bad "$S" sculpt seams.exr --script good.strokes --reduce best -o never.exr
bad "$S" sculpt seams.exr --script good.strokes --undo-cap lots -o never.exr
bad "$S" sculpt seams.exr --script good.strokes
ok "$S" sculpt seams.exr --script good.strokes --gpu --check -o gsculpted.exr --pyramid-out gspyr
has 'check: the incremental columns gap pyramid \(CPU and GPU\) equalled'
check 'cmp -s gsculpted.exr sculpted.exr'
check 'for f in spyr/*.exr; do cmp -s "$f" "g$f" || exit 1; done'
ok "$S" sculpt seams.exr --script good.strokes --gpu --surface smooth --check -o gsculpted.exr --pyramid-out gsspyr
has 'check: the incremental smooth gap pyramid \(CPU and GPU\) equalled'
check 'for f in sspyr-gap/*.exr; do cmp -s "$f" "gsspyr/${f#sspyr-gap/}" || exit 1; done'
ok "$S" pyramid sculpted.exr --surface smooth --gpu -o gfspyr
check 'for f in fspyr-gap/*.exr; do cmp -s "$f" "gfspyr/${f#fspyr-gap/}" || exit 1; done'
bad "$S" sculpt seams.exr --script good.strokes --gpu --backend none -o never.exr
check '[[ ! -e never.exr && ! -e never.png ]]'
mkdir -p mybrushes
printf 'kind = raise\nradius = 3\n' >mybrushes/raise.brush
printf 'kind = raise\nradius = huge\n' >mybrushes/broken.brush
printf 'stroke raise : 5,5 9,9\n' >mine.strokes
ok "$S" sculpt seams.exr --script mine.strokes --brushes mybrushes -o mine.exr
errhas 'warning: skipped a preset: broken.brush:2: bad value'
mkdir -p onlyraise && cp mybrushes/raise.brush onlyraise/
bad "$S" sculpt seams.exr --script good.strokes --brushes onlyraise -o never.exr
errhas "line 2: no brush preset named 'carve'"
bad "$S" sculpt seams.exr --script good.strokes --brushes no-such-dir -o never.exr
ok "$S" bench brushes --size 128 --radius 8,20 --seconds 0.01
has '^carve +20 '
ok "$S" bench rebuild --size 64,100 --radius 4,20 -o rb
check '[[ $(head -1 rb/rebuild.csv) == size,radius,full_ms,incremental_ms,dirty_tiles,texels* ]]'
check '[[ $(wc -l <rb/rebuild.csv) -eq 5 ]]'
check 'awk -F, "NR > 1 && (\$3 <= 0 || \$4 <= 0 || \$5 < 1) { exit 1 }" rb/rebuild.csv'
# what residency costs: the CPU update, and the GPU's every level above
check '[[ $(head -1 rb/rebuild.csv) == *,cpu_update_ms,all_levels_ms,all_levels_passes ]]'
check 'awk -F, "NR > 1 && (\$10 <= 0 || \$11 <= 0 || \$12 < \$7) { exit 1 }" rb/rebuild.csv'
ok "$S" bench methods --size 32 -o bm
# 4 scenes x 2 surface models x 6 methods, the 1- and 4-channel rows, level 0
# in one piece and in pages, a header
check '[[ $(wc -l <bm/methods.csv) -eq 53 ]]'
# pages change where texels are kept, not what the search does
check 'awk -F, "\$3 == \"maxmin-levels\" { l = \$6 \",\" \$7 \",\" \$8 } \$3 == \"maxmin-pages\" { p = \$6 \",\" \$7 \",\" \$8 } END { exit !(l != \"\" && l == p) }" bm/methods.csv'
check 'grep -q "^seams,columns,maxmin,.*,100.000,0,0,1.000$" bm/methods.csv'
check 'grep -q "^seams,smooth,maxmin,.*,100.000,0,0," bm/methods.csv'
ok "$S" bench frames --map 64 --view 32 -o bf
check '[[ $(wc -l <bf/frames.csv) -eq 2 ]]'
check 'head -1 bf/frames.csv | grep -q "^map,view,surface,still_ms,still_fps,painting_ms,painting_fps,half_res_painting_ms,full_redraw_painting_ms,dab_latency_ms,orbit_ms,orbit_fps,full_res_after_ms,orbit_scale$"'
check 'awk -F, "NR == 2 && \$3 == \"smooth\" && \$6 > 0 && \$11 > 0 && (\$14 == 1 ? \$13 == 0 : \$13 > 0) && (\$14 == 1 || \$14 == 2 || \$14 == 4 || \$14 == 8) { ok = 1 } END { exit !ok }" bf/frames.csv'
ok "$S" bench frames --map 64 --view 32 --surface columns -o bfc
check 'awk -F, "NR == 2 && \$3 == \"columns\" { ok = 1 } END { exit !ok }" bfc/frames.csv'
bad "$S" bench rebuild --size 8
bad "$S" bench methods -o afile/sub
bad "$S" bench brushes --radius 0
bad "$S" bench --bogus

# ---- out of memory is an error line, not a crash (not under ASan, which
# needs its address space): the default scene's two blocks need the four
# channels of 4 GiB, over the limit, as soon as its first one appears ----
if ! ldd "$S" | grep -q libasan; then
    (ulimit -v 2000000; "$S" new --scene default --size 16384x16384 -o big.exr) >out.txt 2>err.txt
    check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 ]] && grep -q "out of memory" err.txt'
    check '[[ ! -e big.exr ]]'
fi

# ---- what does not fit in free memory is refused before it is made
# (STRATA_MEMORY_FREE_MIB stands for the machine's free memory): a map of
# 1 GiB in 100 MiB, and the pyramid's textures with none free ----
bad env STRATA_MEMORY_FREE_MIB=100 "$S" new --scene default --size 8192x8192 -o big.exr
errhas '^strata new: an 8192x8192 map( in [0-9] channels)? needs [0-9.]+ [MG]iB of memory, and 100.0 MiB is free$'
check '[[ ! -e big.exr ]]'
bad env STRATA_MEMORY_FREE_MIB=0 "$S" render doc.exr -o nomem.png
errhas 'the gap pyramid of the smooth model on the GPU .*needs .* of memory, and 0 KiB is free'
check '[[ ! -e nomem.png ]]'

# ---- every command against every kind of bad map file ----
for f in missing.exr garbage.exr empty-file.exr truncated.exr nan.exr huge.exr bad.png; do
    bad "$S" info $f
    bad "$S" pyramid $f -o sweep-pyr
    bad "$S" pyramid $f --gpu -o sweep-pyr
    bad "$S" trace $f --dir 1,0,-1 --grid 4x4 -o sweep.exr
    bad "$S" trace $f --dir 1,0,-1 --grid 4x4 --gpu -o sweep.exr
    bad "$S" export $f --height sweep.png
    bad "$S" sculpt $f --script good.strokes -o sweep.exr
    bad "$S" render $f -o sweep.png --size 16x16
    bad env -u DISPLAY "$S" $f --quit
done
check '[[ ! -e sweep.exr && ! -e sweep.png ]]'

# ---- a directory the user may not write (root ignores permission bits, so
# run as an unprivileged user there) ----
ro=$(mktemp -d /tmp/strata-ro-XXXXXX)
chmod 755 "$ro"
cp doc.exr "$ro/doc.exr"
chmod 644 "$ro/doc.exr"
mkdir "$ro/locked"
cp doc.exr "$ro/locked/doc.exr"
chmod 444 "$ro/locked/doc.exr"
chmod 555 "$ro/locked"
as_user=()
if [[ $(id -u) -eq 0 ]]; then
    as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
fi
bin_dir=$(dirname "$S")
if "${as_user[@]}" test -x "$S" 2>/dev/null && "${as_user[@]}" test -r "$ro/doc.exr"; then
    cp "$ro/locked/doc.exr" locked-before.exr
    bad "${as_user[@]}" "$S" new --scene weave --size 16x16 -o "$ro/locked/doc.exr"
    errhas 'Permission denied'
    bad "${as_user[@]}" "$S" export "$ro/doc.exr" --height "$ro/locked/h.png"
    bad "${as_user[@]}" "$S" pyramid "$ro/doc.exr" -o "$ro/locked/pyr"
    bad "${as_user[@]}" "$S" trace "$ro/doc.exr" --dir 1,0,-1 --grid 4x4 -o "$ro/locked/h.exr"
    check "cmp -s locked-before.exr '$ro/locked/doc.exr'"
    check "[[ \$(ls -A '$ro/locked' | wc -l) -eq 1 ]]"
else
    echo "note: skipped the read-only directory cases: $bin_dir is not reachable by an unprivileged user"
fi
chmod -R u+w "$ro"
rm -rf "$ro"

echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
