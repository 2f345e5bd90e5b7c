#!/usr/bin/env bash
# Every shader strata compiles passes the Khronos reference compiler
# (glslangValidator, strict GLSL 330): llvmpipe accepts more than strict
# drivers do. The sources come from glsl_sources, every program in every
# variant of its defines; and what real commands compile (their sources
# written by $STRATA_SHADER_DUMP) must be among them, so that the list
# cannot drift from what runs. The engine export's files are checked too.
set -u
S=${1:?usage: test_glsl.sh path/to/strata path/to/glsl_sources}
G=${2:?usage: test_glsl.sh path/to/strata path/to/glsl_sources}
T=$(mktemp -d /tmp/strata-glsl-XXXXXX)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 2
pass=0
failed=0
check() { if eval "$1"; then pass=$((pass + 1)); else echo "FAIL: $1"; failed=$((failed + 1)); fi; }
command -v glslangValidator >/dev/null || { echo "FAIL: glslangValidator is missing (scripts/setup.sh installs glslang-tools)"; exit 1; }

mkdir all ran
check '"$G" all'
n=$(ls all | wc -l)
check '[[ $n -ge 70 ]]'
bad=0
for f in all/*; do
    if ! glslangValidator "$f" >log.txt 2>&1; then
        echo "FAIL: $f: $(grep -m2 ERROR log.txt | tr '\n' ' ')"
        bad=$((bad + 1))
    fi
done
check '[[ $bad -eq 0 ]]'
echo "$n sources, $bad rejected"

# what the commands compile is in the list: every surface model, reduction,
# atlas or not, level 0 and the map copy in pages or not
"$S" new --scene default --size 97x71 -o d.exr >/dev/null
"$S" new --scene single --size 97x71 -o h.exr >/dev/null
export STRATA_SHADER_DUMP=$T/ran
for m in d.exr h.exr; do
    for sf in smooth columns; do
        check '"$S" render $m -o r.png --size 32x24 --surface $sf --cost >/dev/null'
        check '"$S" render $m -o r.png --size 32x24 --surface $sf --view inversions >/dev/null'
        check '"$S" trace $m --dir 1,0.2,0.1 --start-height 0.3 --grid 8x8 --gpu --surface $sf -o t.exr >/dev/null'
        check '"$S" trace $m --dir 1,0.2,-0.1 --grid 8x8 --gpu --method maxmin-paper --surface $sf -o t.exr >/dev/null'
        check '"$S" pyramid $m --gpu --surface $sf -o p >/dev/null'
    done
done
check '"$S" sculpt d.exr --gpu --script /dev/null -o s.exr >/dev/null'
unset STRATA_SHADER_DUMP
ran=$(ls ran | wc -l)
check '[[ $ran -ge 10 ]]'
missing=0
for f in ran/*; do
    [[ -e all/$(basename "$f") ]] || { echo "FAIL: $(basename "$f") was compiled, and is not in glsl_sources' list"; missing=$((missing + 1)); }
done
check '[[ $missing -eq 0 ]]'
echo "$ran sources compiled by the commands, $missing not in the list"

# the engine export's shaders, as an engine would compile them
for sf in smooth columns; do
    check '"$S" export d.exr --shader glsl eng-$sf --surface $sf >/dev/null'
    for f in strata_relief.vert strata_relief.frag strata_material.vert strata_material.frag; do
        check 'glslangValidator eng-$sf/$f >log.txt 2>&1'
    done
done

echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
