#!/usr/bin/env bash
# The Godot export in the real engine (Debian's godot3, Godot 3.2, under
# Xvfb on llvmpipe): a project from a fresh `strata export --shader godot`
# runs as it is; with strata shading on, its window equals `strata render`
# of the same camera within 2 LSB on 99% of the relief's pixels, and a cube
# through the relief occludes it exactly where it is nearer (judged against
# strata's own search of each pixel's ray). The default scene, and a
# sculpted one with a floating tube (an overhang) and a trench, also seen
# from inside the volume under the tube; the column model's material; and
# the relief instanced from a folder of another project.
set -u
S=${1:?usage: test_godot.sh path/to/strata path/to/godot_check}
CHECK=${2:?usage: test_godot.sh path/to/strata path/to/godot_check}
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d /tmp/strata-godot-XXXXXX)
pass=0
failed=0
check() { if eval "$1"; then pass=$((pass + 1)); else echo "FAIL: $1"; failed=$((failed + 1)); fi; }
command -v godot3 >/dev/null || { echo "FAIL: godot3 is missing (scripts/setup.sh installs it)"; exit 1; }
DISPLAY_NUM=$((200 + $$ % 500))
Xvfb :$DISPLAY_NUM -screen 0 1024x768x24 -ac -nolisten tcp >/dev/null 2>&1 &
XPID=$!
trap 'kill $XPID 2>/dev/null; rm -rf "$T"' EXIT
export DISPLAY=:$DISPLAY_NUM
sleep 1
cd "$T" || exit 2

# runs the project in folder $1 with shot.tscn, writing $2; the rest of the
# arguments are the environment it runs in
shot() {
    local dir=$1 out=$2
    shift 2
    cp "$HERE/godot/shot.gd" "$HERE/godot/shot.tscn" "$dir/"
    env "$@" STRATA_SHOT="$T/$out" timeout 120 godot3 --path "$dir" --audio-driver Dummy \
        res://shot.tscn >"$T/$out.log" 2>&1
    ! grep -E "SHADER ERROR|SCRIPT ERROR|Parse Error" "$T/$out.log" && [[ -s "$T/$out" ]]
}

"$S" new --scene default --size 150x130 -o default.exr >/dev/null
"$S" new --scene single --size 160x128 -o single.exr >/dev/null
cat >edits.strokes <<'STROKES'
stroke add radius=9 height=0.55 : 25,30 135,95
stroke carve radius=6 height=0.2 : 90,8 70,120
STROKES
check '"$S" sculpt single.exr --script edits.strokes -o sculpted.exr >/dev/null'
for map in default sculpted; do
    check '"$S" export $map.exr --shader godot $map-godot >export.txt'
    check 'grep -q "wrote a Godot 3 project" export.txt'
    check '[[ -s $map-godot/project.godot && -s $map-godot/strata_relief.shader && -s $map-godot/strata_atlas.f32 ]]'
    check '"$S" render $map.exr -o $map-want.png --size 512x384 >/dev/null'
    # as the folder is: Godot's own lights, no error
    check 'shot $map-godot $map-lit.png'
    # strata shading: strata render's image
    check 'shot $map-godot $map-strata.png STRATA_SHADING=1'
    check '"$CHECK" near $map-strata.png $map-want.png 2'
    # a cube through the middle of the relief, out of its top
    box=$(awk 'BEGIN { print 0.3*150, 0.32*130, -2, 0.55*150, 0.6*130, 30 }')
    check 'shot $map-godot $map-cube.png STRATA_SHADING=1 STRATA_CUBE="$box"'
    check '"$CHECK" occlusion $map.exr $map-cube.png $box'
done
# the column model's material too
check '"$S" export default.exr --shader godot columns-godot --surface columns >/dev/null'
check '"$S" render default.exr -o columns-want.png --size 512x384 --surface columns >/dev/null'
check 'shot columns-godot columns-strata.png STRATA_SHADING=1'
check '"$CHECK" near columns-strata.png columns-want.png 2'

# first person: the eye inside the volume, under the sculpted tube (the
# material draws the box's far faces, and the rays start at the eye)
check '"$S" render sculpted.exr -o inside-want.png --size 512x384 --camera 120,3,0.15 --look-at 80,62,0.45 >/dev/null'
check 'shot sculpted-godot inside.png STRATA_SHADING=1 STRATA_CAMERA="120 3 0.15 80 62 0.45"'
check '"$CHECK" near inside.png inside-want.png 2'

# into a project of one's own: the relief's four files (and the view's
# script) in a folder of it, instanced in a scene of its own with a camera
# placed by strata_view.gd: the textures load from that folder, and the
# image is strata's again
mkdir -p game/relief
printf 'config_version=4\n\n[application]\nrun/main_scene="res://main.tscn"\n\n[display]\nwindow/size/width=512\nwindow/size/height=384\n' >game/project.godot
for f in strata_relief.tscn strata_relief.gd strata_relief.shader strata_atlas.f32 strata_leaf.f32 strata_view.gd; do
    cp default-godot/$f game/relief/
done
cat >game/main.tscn <<'SCENE'
[gd_scene load_steps=4 format=2]

[ext_resource path="res://shot.gd" type="Script" id=1]
[ext_resource path="res://relief/strata_relief.tscn" type="PackedScene" id=2]
[ext_resource path="res://relief/strata_view.gd" type="Script" id=3]

[node name="Shot" type="Node"]
script = ExtResource( 1 )

[node name="Strata" type="Spatial" parent="."]
script = ExtResource( 3 )

[node name="Relief" parent="Strata" instance=ExtResource( 2 )]

[node name="Camera" type="Camera" parent="Strata"]
fov = 45.0
near = 0.1
far = 100.0
SCENE
cp "$HERE/godot/shot.gd" game/
check 'env STRATA_SHADING=1 STRATA_SHOT="$T/game.png" timeout 120 godot3 --path game --audio-driver Dummy >game.log 2>&1; ! grep -E "SHADER ERROR|SCRIPT ERROR" game.log'
check '"$CHECK" near game.png default-want.png 2'

# the Godot folder's names: one export replaces another's, never a file of the user's
check '"$S" export default.exr --shader godot default-godot >/dev/null'
mkdir mine && echo "my notes" >mine/README.md
check '! "$S" export default.exr --shader godot mine >/dev/null 2>err.txt'
check 'grep -q "no export wrote it" err.txt && [[ $(cat mine/README.md) == "my notes" ]]'

echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
