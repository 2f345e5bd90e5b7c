#!/usr/bin/env bash
# The editor in a real GLFW window under Xvfb: screenshots with real content,
# replays through the live pipeline, undo, save and reload, failed saves, and
# the recovery file after SIGTERM and after the display goes away.
set -u
S=${1:?usage: test_editor.sh path/to/strata}
X=${EXRTOOL:?EXRTOOL must name the exrtool helper}
T=$(mktemp -d /tmp/strata-editor-XXXXXX)
chmod 755 "$T"
XVFB_PID=
cleanup() {
    [[ -n $XVFB_PID ]] && kill "$XVFB_PID" 2>/dev/null
    chmod -R u+w "$T" 2>/dev/null
    mountpoint -q "$T/full" 2>/dev/null && umount "$T/full"
    rm -rf "$T"
}
trap cleanup EXIT
cd "$T" || exit 2
pass=0
failed=0
note_fail() { echo "FAIL: $*"; failed=$((failed + 1)); }
check() { if eval "$1"; then pass=$((pass + 1)); else note_fail "$1"; fi; }

# one X server for all runs, without access control so that the
# unprivileged user of the permission cases can connect too
for n in $(seq 90 120); do
    if [[ ! -e /tmp/.X$n-lock ]]; then DISPLAY_NUM=$n; break; fi
done
Xvfb :$DISPLAY_NUM -screen 0 1400x900x24 -ac -nolisten tcp >/dev/null 2>&1 &
XVFB_PID=$!
export DISPLAY=:$DISPLAY_NUM
for _ in $(seq 50); do [[ -e /tmp/.X11-unix/X$DISPLAY_NUM ]] && break; sleep 0.1; done
export STRATA_RECOVERY=$T/recovery.exr
PANEL=250

run() { "$@" >out.txt 2>err.txt; }

# the built-in default scene, with real content
check 'run "$S" --screenshot s0.png --quit'
check 'grep -q "wrote s0.png" out.txt'
check '[[ $("$X" pngcolors s0.png $PANEL) -gt 300 ]]'
check '[[ ! -e $STRATA_RECOVERY ]]'

"$S" new --scene default --size 512x512 -o d.exr >/dev/null
cat >r.strokes <<'STROKES'
stroke carve height=0.12 radius=14 : 100,300 400,320
stroke add height=0.6 radius=10 : 80,120 430,140
stroke raise strength=0.3 radius=40 : 250,250
STROKES
printf '%s\nundo\nundo\nundo\n' "$(cat r.strokes)" >ru.strokes

check 'run "$S" d.exr --screenshot a0.png --quit'
check 'run "$S" edit d.exr --replay r.strokes --screenshot a1.png --quit'
check 'grep -q "replay done (3 lines)" out.txt'
# scripted, not asked: a --quit without --save says the changes go
check 'grep -q "note: --quit without --save: the replay.s changes are not saved" err.txt'
check '[[ $("$X" pngdiff a0.png a1.png $PANEL) -gt 1000 ]]'
# undo after the replay gives back the first image
check 'run "$S" d.exr --replay ru.strokes --screenshot a2.png --quit'
check '[[ $("$X" pngdiff a0.png a2.png $PANEL) -eq 0 ]]'
check '! grep -q "not saved" err.txt' # undone: nothing to lose

# bench scale measures the editor too where there is a display: a row per
# kind, opening to the finished first frame
check 'run "$S" bench scale --size 64 --no-compression -o bs'
check '[[ $(grep -c "^64,[124],edit," bs/scale.csv) -eq 3 ]] && ! grep -q "no DISPLAY" out.txt'
# and refuses to time, as the editor, the headless render of an editor that
# could not open its window
run env -u WAYLAND_DISPLAY DISPLAY=:12345 "$S" bench scale --size 64 --no-compression -o bs-dead
check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 ]] && grep -q "could not open a window" err.txt'

# the column model is another surface: the same map looks different
check 'run "$S" d.exr --surface columns --screenshot a0c.png --quit'
# opening builds the pyramid once, on the GPU (the stages through the
# progress hook the window chains to); a first frame, only looked at, needs no
# CPU copy of it
check 'run env STRATA_PROGRESS=lines "$S" d.exr --screenshot a0p.png --quit'
check 'grep -q "edit: building the pyramid on the GPU" err.txt'
check '! grep -q "reading the pyramid back" err.txt && ! grep -q "building the gap pyramid" err.txt'
# nor of the map's texels: they are on the GPU only, until the CPU reads them
check '! grep -q "reading the map back" err.txt'
# a replay starts once they have come back between frames (through pixel
# buffers, no frame waiting): its first edit reads nothing back at once, and
# the CPU never builds the pyramid
check 'run env STRATA_PROGRESS=lines "$S" d.exr --replay r.strokes --screenshot a1p.png --quit'
check '! grep -q "reading the pyramid back\|reading the map back\|building the gap" err.txt'
check '[[ $("$X" pngdiff a1.png a1p.png $PANEL) -eq 0 ]]'
# a save with no edit reads the map back whole: a 4-layer map from RGBA
# textures, a height field from its one channel, at odd sizes
"$S" new --scene single --size 301x203 -o hf.exr >/dev/null
for f in d hf; do
    check "run env STRATA_PROGRESS=lines \"\$S\" $f.exr --save $f-again.exr --quit"
    check '[[ $(grep -c "edit: reading the map back from the GPU" err.txt) -eq 1 ]]'
    check "\"\$X\" same $f.exr $f-again.exr"
done
check '[[ $("$X" pngdiff a0.png a0c.png $PANEL) -gt 1000 ]]'
run "$S" d.exr --surface voxels --quit
check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 ]] && grep -q "smooth or columns" err.txt'

# save, then reload: the same map bit for bit as the same script through sculpt
check 'run "$S" d.exr --replay r.strokes --save saved.exr --quit'
check 'run "$S" sculpt d.exr --script r.strokes -o sculpted.exr'
check 'cmp -s saved.exr sculpted.exr'
check 'run "$S" saved.exr --screenshot a3.png --quit'
check '[[ $("$X" pngdiff a1.png a3.png $PANEL) -eq 0 ]]'

# no painted frame waits for the GPU: apitrace records every GL call of a
# replay (strokes, an undo and a redo) and scripts/gl-calls.sh counts, per
# frame that shows the view, glFinish, query results read before they are
# there, glReadPixels into client memory, and glGet* calls
if command -v apitrace >/dev/null; then
    printf '%s\nundo\nredo\n' "$(cat r.strokes)" >gl.strokes
    check 'bash "$(dirname "$0")/../scripts/gl-calls.sh" "$S" d.exr gl.strokes "$T/gl.trace" >gl.txt'
    check '[[ $(awk "/^painted_frames/ { print \$2 }" gl.txt) -ge 5 ]]'
    check 'grep -q "^painted_max finish=0 blocking_queries=0 client_reads=0 gets=" gl.txt'
    check '[[ $(sed -n "s/^painted_max .*gets=//p" gl.txt) -le 16 ]]'
    # the counts can fail: the pixel buffers' reads are counted, and so are
    # the reads that fill them
    check '[[ $(grep -c "pbo_reads=[1-9]" gl.txt) -ge 1 ]]'
    rm -f "$T/gl.trace"
else
    note_fail "apitrace is missing (scripts/setup.sh installs it)"
fi

# a bad replay script is one error line and exit 1, before any window
run "$S" d.exr --replay nosuch.strokes --quit
check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 ]]'

# a save into a directory the user may not write fails, and the old file stays
mkdir -p ro
cp d.exr ro/doc.exr
chmod 444 ro/doc.exr
chmod 555 ro
as_user=()
[[ $(id -u) -eq 0 ]] && as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
if "${as_user[@]}" test -x "$S" 2>/dev/null; then
    run "${as_user[@]}" env HOME="$T" "$S" ro/doc.exr --replay r.strokes --save ro/doc.exr --quit
    check '[[ $? -eq 1 ]] && grep -q "Permission denied" err.txt'
    check 'cmp -s ro/doc.exr d.exr'
    check '[[ $(ls -A ro | wc -l) -eq 1 ]]'
else
    echo "note: skipped the read-only case: $S is not reachable by an unprivileged user"
fi

# a full disk: a small tmpfs (root may mount one)
mkdir -p full
if [[ $(id -u) -eq 0 ]] && mount -t tmpfs -o size=512k tmpfs full 2>/dev/null; then
    "$S" new --scene single --size 64x64 -o full/doc.exr >/dev/null
    cp full/doc.exr small-before.exr
    run "$S" d.exr --save full/doc.exr --quit
    check '[[ $? -eq 1 ]] && grep -q "No space left" err.txt'
    check 'cmp -s full/doc.exr small-before.exr'
    check '[[ $(ls -A full | wc -l) -eq 1 ]]'
    umount full
else
    echo "note: skipped the full-disk case: no tmpfs could be mounted here"
fi

# a save that fails keeps the changes: they go to the recovery file, and the
# error says so
run "$S" d.exr --replay r.strokes --save nosuch/dir/doc.exr --quit
check '[[ $? -eq 1 ]] && grep -q "No such file" err.txt && grep -q "changes are in the recovery file" err.txt'
check '"$X" same sculpted.exr "$STRATA_RECOVERY"'
rm -f "$STRATA_RECOVERY"
# and when the recovery file cannot be written either, it says that (not
# that an autosave failed)
run env STRATA_RECOVERY="$T/nosuch/recovery.exr" "$S" d.exr --replay r.strokes \
    --save nosuch/dir/doc.exr --quit
check '[[ $? -eq 1 ]] && grep -q "nor could the changes go to the recovery file" err.txt'
check '! grep -q "autosave" err.txt'
# with nothing unsaved, a failed save claims no recovery file
run "$S" d.exr --save nosuch/dir/doc.exr --quit
check '[[ $? -eq 1 ]] && grep -q "No such file" err.txt && ! grep -q "recovery file" err.txt'
check '[[ ! -e "$STRATA_RECOVERY" ]]'
# a save to another format is refused before the session opens
run "$S" d.exr --replay r.strokes --save doc.png --quit
check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 ]] && grep -q "a map document is an .exr file" err.txt'
check '[[ ! -e doc.png && ! -e "$STRATA_RECOVERY" ]]'

run "$S" d.exr --screenshot shot.jpg --quit
check '[[ $? -eq 1 && $(wc -l <err.txt) -eq 1 && ! -e shot.jpg ]] && grep -q "written as PNG" err.txt'

# --brushes DIR: the editor's presets (and its replay's) come from there
mkdir -p mybrushes
cp "$(dirname "$0")/../brushes/raise.brush" mybrushes/mine.brush
echo "stroke mine radius=12 : 40,40 90,60" >mine.strokes
run "$S" d.exr --replay mine.strokes --quit
check '[[ $? -eq 1 ]] && grep -q "mine" err.txt'
check 'run "$S" d.exr --brushes mybrushes --replay mine.strokes --save mine.exr --quit'
check '"$S" sculpt d.exr --brushes mybrushes --script mine.strokes -o mine-sculpted.exr >/dev/null'
check '"$X" same mine.exr mine-sculpted.exr && ! "$X" same mine.exr d.exr'

# an autosave that keeps failing is reported once, on stderr and in the panel
# (warning colour), however often it is tried
for i in $(seq 30); do echo "stroke raise radius=8 : $((i * 15)),200"; done >many.strokes
run env STRATA_RECOVERY="$T/nosuch/recovery.exr" "$S" d.exr --replay many.strokes --autosave 0.01 \
    --screenshot f0.png --quit
check '[[ $? -eq 0 && $(grep -c "autosave failed" err.txt) -eq 1 ]]'
check '[[ $("$X" pngcount f0.png 0 $PANEL 255 191 76) -gt 40 ]]'

# Starts the editor on d.exr replaying $1 in the background, its output in
# $2 (any further words go before the command: an environment, say), and
# waits until the replay is done; $pid is the editor's.
replay_in_background() {
    local strokes=$1 log=$2
    shift 2
    "$@" "$S" d.exr --replay "$strokes" >"$log" 2>&1 &
    pid=$!
    for _ in $(seq 300); do grep -q "replay done" "$log" 2>/dev/null && break; sleep 0.1; done
    sleep 0.5
}

# SIGTERM: the recovery file holds the edited map, and --recover opens it
replay_in_background r.strokes term.txt
kill -TERM $pid
wait $pid
code=$?
check '[[ $code -eq 143 ]]'
check 'grep -q "recovery file at" term.txt'
check '"$X" same sculpted.exr "$STRATA_RECOVERY"'
check 'run "$S" d.exr --screenshot b0.png --quit'
check 'grep -q "a recovery file from an earlier session" out.txt'
check 'run "$S" --recover --screenshot b1.png --quit'
check '[[ $("$X" pngdiff a1.png b1.png $PANEL) -eq 0 ]]'

# the display going away (its X server stops): Xlib ends the process from
# inside the session, and the unsaved changes still go to the recovery file
mv "$STRATA_RECOVERY" "$T/recovery-term.exr"
for n in $(seq 121 150); do
    if [[ ! -e /tmp/.X$n-lock ]]; then LOST_NUM=$n; break; fi
done
Xvfb :$LOST_NUM -screen 0 800x600x24 -ac -nolisten tcp >/dev/null 2>&1 &
lost_pid=$!
for _ in $(seq 50); do [[ -e /tmp/.X11-unix/X$LOST_NUM ]] && break; sleep 0.1; done
replay_in_background r.strokes lost.txt env DISPLAY=:$LOST_NUM
kill $lost_pid
wait $lost_pid 2>/dev/null
wait $pid
code=$?
check '[[ $code -eq 1 ]]'
check 'grep -q "lost the display; the unsaved changes are in the recovery file" lost.txt'
check '"$X" same sculpted.exr "$STRATA_RECOVERY"'

# strokes undone leave nothing unsaved: the next signal writes no recovery
mv "$STRATA_RECOVERY" "$T/recovery-lost.exr"
replay_in_background ru.strokes undone.txt
kill -TERM $pid
wait $pid
check 'grep -q "stopped by signal 15; nothing unsaved" undone.txt'
check '[[ ! -e "$STRATA_RECOVERY" ]]'
mv "$T/recovery-lost.exr" "$STRATA_RECOVERY"

# a recovered document is unsaved until it is saved: the recovery file
# stays after a session that did not save it, and goes with the save
check 'run "$S" --recover --screenshot r0.png --quit'
check '[[ -e "$STRATA_RECOVERY" ]]'
check 'run "$S" --recover --save recovered.exr --quit'
check '"$X" same sculpted.exr recovered.exr && [[ ! -e "$STRATA_RECOVERY" ]]'
# the editor started with an earlier session's work there asks about it in
# the panel (warning colour), and says where it is on stdout
cp "$T/recovery-term.exr" "$STRATA_RECOVERY"
check 'run "$S" d.exr --screenshot q0.png --quit'
check 'grep -q "a recovery file from an earlier session is at $STRATA_RECOVERY" out.txt'
check '[[ $("$X" pngcount q0.png 0 $PANEL 255 191 76) -gt 40 && $("$X" pngcount a0.png 0 $PANEL 255 191 76) -lt 5 ]]'
check '[[ -s "$STRATA_RECOVERY" ]]'
rm -f "$STRATA_RECOVERY"

# the open and save buttons (Ctrl+O, Ctrl+Shift+S): the desktop's dialog where
# there is one (here a stand-in zenity on PATH that answers with a path), the
# typed path otherwise; real key presses through XTEST
if command -v xdotool >/dev/null; then
    mkdir -p bin
    cat >bin/zenity <<ZEN
#!/bin/sh
echo "\$*" >>"$T/dialog.log"
case "\$*" in *--save*) echo "$T/chosen" ;; *) echo "$T/other.exr" ;; esac
ZEN
    chmod +x bin/zenity
    "$S" new --scene seams --size 96x96 -o other.exr >/dev/null
    # waits up to 20 s for a line in a file
    wait_for() { for _ in $(seq 200); do grep -q "$1" "$2" 2>/dev/null && return 0; sleep 0.1; done; return 1; }
    # until FILE has N lines with PATTERN (20 s at most)
    wait_count() { for _ in $(seq 200); do [[ $(grep -c "$1" "$2" 2>/dev/null) -ge $3 ]] && return 0; sleep 0.1; done; return 1; }
    # the editor's window once it is mapped, focused (a window found before
    # it is viewable refuses the focus, so this tries again for up to 20 s)
    focus_editor() {
        for _ in $(seq 100); do
            wid=$(xdotool search --onlyvisible --name '^strata' 2>/dev/null | head -1)
            [[ -n $wid ]] && xdotool windowfocus --sync "$wid" 2>/dev/null && return 0
            sleep 0.2
        done
        return 1
    }
    session() { # session MAP ENV...: the editor on MAP, its window focused
        local map=$1
        shift
        env "$@" "$S" "$map" >ed.txt 2>&1 &
        ed_pid=$!
        # no window: say what the editor said (and how it ended, if it did)
        focus_editor || { echo "editor output:"; cat ed.txt; kill -0 $ed_pid 2>/dev/null ||
            { wait $ed_pid; echo "editor exited with $?"; }; return 1; }
    }
    check 'session d.exr PATH="$T/bin:$PATH"'
    xdotool key ctrl+o
    check 'wait_for "opened $T/other.exr" ed.txt'
    xdotool key ctrl+shift+s
    check 'wait_for "saved $T/chosen.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check 'cmp -s chosen.exr other.exr'
    check '[[ $(grep -c -- "--file-selection" dialog.log) -eq 2 && $(grep -c -- "--save --confirm-overwrite" dialog.log) -eq 1 ]]'
    # a cancelled dialog changes nothing (the stand-in says it was asked)
    printf '#!/bin/sh\necho cancelled >>"%s/dialog.log"\nexit 1\n' "$T" >bin/zenity
    check 'session d.exr PATH="$T/bin:$PATH"'
    xdotool key ctrl+shift+s
    check 'wait_for "^cancelled$" dialog.log'
    sleep 0.5
    kill -TERM $ed_pid; wait $ed_pid
    check '! grep -q "strata edit: saved" ed.txt'
    # no dialog: the panel's typed path
    check 'session d.exr STRATA_DIALOG=none'
    xdotool key ctrl+o
    xdotool type --delay 5 "$T/other.exr"
    xdotool key Return
    check 'wait_for "opened $T/other.exr" ed.txt'
    xdotool key ctrl+shift+s
    xdotool key --repeat 200 --delay 2 BackSpace
    xdotool type --delay 5 "$T/typed"
    xdotool key Return
    check 'wait_for "saved $T/typed.exr" ed.txt'
    # the name offered is replaced by what is typed, not added to
    xdotool key ctrl+shift+s
    xdotool type --delay 5 "fresh"
    xdotool key Return
    check 'wait_for "saved fresh.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check 'cmp -s typed.exr other.exr && cmp -s fresh.exr other.exr'
    # an idle editor costs nothing: once the view is complete and its
    # samples gathered (16 a pixel, which takes a few seconds on a busy
    # llvmpipe) it waits for input (CPU seconds over 3 idle seconds, from
    # /proc; tried for up to 30 s)
    check 'session d.exr STRATA_DIALOG=none'
    sleep 4
    cpu() { awk '{ print $14 + $15 }' /proc/$ed_pid/stat; }
    ticks=$(getconf CLK_TCK)
    for _ in $(seq 10); do
        c0=$(cpu); sleep 3; c1=$(cpu)
        [[ -n $c0 && -n $c1 && $(( (c1 - c0) * 100 / ticks )) -lt 30 ]] && break
    done
    # the editor is still there, and under 0.3 s of CPU in 3 s
    check "kill -0 $ed_pid && [[ -n \$c0 && -n \$c1 ]]"
    check "[[ \$(( (c1 - c0) * 100 / ticks )) -lt 30 ]]"
    kill -TERM $ed_pid; wait $ed_pid
    # after the first frame, the texels and the pyramid come back between
    # frames: a stroke made once they are back reads nothing more back (no
    # stage), and what it changed is saved
    "$S" new --scene default --size 1024x1024 -o big.exr >/dev/null
    cp big.exr big-before.exr
    check 'session big.exr STRATA_DIALOG=none STRATA_PROGRESS=lines'
    sleep 4
    xdotool mousemove --window "$wid" 700 450 mousedown 1
    for x in 710 730 750 770 790; do xdotool mousemove --window "$wid" $x 450; sleep 0.05; done
    xdotool mouseup 1
    sleep 0.5
    xdotool key ctrl+s
    check 'wait_for "saved big.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check 'grep -q "building the pyramid on the GPU" ed.txt'
    check '! grep -q "reading the map back\|reading the pyramid back\|building the gap" ed.txt'
    check '! cmp -s big.exr big-before.exr'
    # a pyramid that does not fit in free memory is refused, with what it
    # needs, and the editor goes on with the surface it had: on this
    # 1024 x 1024 4-layer map the column model's pyramid fits in 60 MiB and
    # the smooth model's does not (M switches to it)
    cp big-before.exr mem.exr
    env STRATA_MEMORY_FREE_MIB=60 STRATA_DIALOG=none "$S" mem.exr --surface columns >ed.txt 2>&1 &
    ed_pid=$!
    check 'focus_editor'
    xdotool key m
    check 'wait_for "the gap pyramid of the smooth model needs [0-9.]* MiB of memory, and 60.0 MiB is free" ed.txt'
    sleep 0.5
    xdotool mousemove --window "$wid" 700 450 mousedown 1
    for x in 710 730 750; do xdotool mousemove --window "$wid" $x 450; sleep 0.05; done
    xdotool mouseup 1
    sleep 0.5
    xdotool key ctrl+s
    check 'wait_for "saved mem.exr" ed.txt'
    check "kill -0 $ed_pid"
    kill -TERM $ed_pid; wait $ed_pid
    check '! cmp -s mem.exr big-before.exr'
    check '[[ $(grep -c "needs" ed.txt) -eq 1 ]]'
    # a window shorter than the panel: the wheel over the panel scrolls its
    # rows (not the view) down to the last, where the save button works (at
    # the bottom, its row is 150 px above the window's lower edge; unscrolled,
    # that point is the height slider)
    cp d.exr short.exr
    env STRATA_DIALOG=none "$S" short.exr --window 1000x420 >ed.txt 2>&1 &
    ed_pid=$!
    check 'focus_editor'
    xdotool mousemove --window "$wid" 100 200
    for _ in $(seq 15); do xdotool click 5; done
    sleep 0.5
    xdotool mousemove --window "$wid" 30 274 click 1
    sleep 0.5
    xdotool key Return
    check 'wait_for "saved short.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    # an import opened in the editor is saved beside it, never over it
    "$S" export other.exr --height other16.png >/dev/null
    cp other16.png other16-before.png
    check 'session other16.png STRATA_DIALOG=none'
    xdotool key ctrl+s
    check 'wait_for "saved other16.exr" ed.txt && [[ -s other16.exr ]]'
    kill -TERM $ed_pid; wait $ed_pid
    check 'cmp -s other16.png other16-before.png'
    # the title's mark: a recovered document is unsaved (and saves to the map
    # its work came from); a stroke marks the document, and undoing it back
    # to what was saved clears the mark
    title_ends() { # title_ends PATTERN: waits up to 10 s for the title to match
        for _ in $(seq 100); do
            xdotool getwindowname "$wid" 2>/dev/null | grep -q -- "$1" && return 0
            sleep 0.1
        done
        return 1
    }
    cp "$T/recovery-term.exr" "$STRATA_RECOVERY"
    check 'session --recover STRATA_DIALOG=none'
    check 'title_ends "d.exr \*$"'
    kill -TERM $ed_pid; wait $ed_pid
    check 'session d.exr STRATA_DIALOG=none'
    check 'title_ends "d.exr$"'
    sleep 1
    xdotool mousemove --window "$wid" 700 450 mousedown 1
    for x in 710 730 750 770 790; do xdotool mousemove --window "$wid" $x 450; sleep 0.05; done
    xdotool mouseup 1
    check 'title_ends "d.exr \*$"'
    xdotool key ctrl+z
    check 'title_ends "d.exr$"'
    kill -TERM $ed_pid; wait $ed_pid
    check 'grep -q "nothing unsaved" ed.txt'
    # quitting with unsaved changes asks first (Ctrl+Q, as closing the
    # window); Esc keeps them; the answer is for those changes: after a new
    # stroke, or a save and a new stroke, Q alone quits nothing, and the
    # question comes again; Ctrl+S saves, then quits
    paint() {
        xdotool mousemove --window "$wid" 700 450 mousedown 1
        for x in 710 730 750; do xdotool mousemove --window "$wid" $x 450; sleep 0.05; done
        xdotool mouseup 1
    }
    # a session on a copy of d.exr with a stroke, and Ctrl+Q asked
    asked_to_quit() {
        cp d.exr asked.exr
        check 'session asked.exr STRATA_DIALOG=none'
        sleep 1
        paint
        check 'title_ends "asked.exr \*$"'
        xdotool key ctrl+q
        sleep 0.5
        check "kill -0 $ed_pid"
    }
    asked_to_quit
    xdotool key Escape
    sleep 0.3
    xdotool key q
    sleep 1
    check "kill -0 $ed_pid"
    xdotool key ctrl+q
    sleep 0.5
    paint
    sleep 0.5
    xdotool key q
    sleep 1
    check "kill -0 $ed_pid"
    xdotool key ctrl+s
    check 'wait_for "saved asked.exr" ed.txt'
    paint
    check 'title_ends "asked.exr \*$"'
    xdotool key q
    sleep 1
    check "kill -0 $ed_pid"
    xdotool key ctrl+q
    sleep 0.5
    check "kill -0 $ed_pid"
    xdotool key q
    wait $ed_pid
    check '[[ $? -eq 0 ]]'
    rm -f "$STRATA_RECOVERY"
    asked_to_quit
    xdotool key ctrl+s
    wait $ed_pid
    check '[[ $? -eq 0 ]] && grep -q "saved asked.exr" ed.txt && ! cmp -s asked.exr d.exr'
    check '[[ ! -e "$STRATA_RECOVERY" ]]'

    # opening another map with unsaved changes asks first, whether the path
    # is typed (Ctrl+O), comes from the open button, or is a file dropped on
    # the window; Esc keeps the changes, Enter lets them go, Ctrl+S saves
    # them first
    D=${XDND_DROP:?XDND_DROP must name the xdnd_drop helper}
    cp d.exr ask.exr
    cp d.exr ask-before.exr
    check 'session ask.exr STRATA_DIALOG=none'
    sleep 1
    paint
    check 'title_ends "ask.exr \*$"'
    xdotool key ctrl+o
    xdotool type --delay 5 "$T/other.exr"
    xdotool key Return
    check 'wait_for "asked before opening $T/other.exr" ed.txt'
    sleep 0.5
    check '! grep -q "opened" ed.txt && title_ends "ask.exr \*$"'
    xdotool key Escape
    sleep 0.5
    check '! grep -q "opened" ed.txt && title_ends "ask.exr \*$"'
    # the open button (at 606 px down the panel of an 800-pixel window)
    xdotool mousemove --window "$wid" 200 606 click 1
    sleep 0.3
    xdotool type --delay 5 "$T/other.exr"
    xdotool key Return
    check 'wait_count "asked before opening $T/other.exr" ed.txt 2 && [[ $(grep -c "asked before opening $T/other.exr" ed.txt) -eq 2 ]]'
    # a stroke after the question voids it: Enter then opens nothing
    paint
    sleep 0.5
    xdotool key Return
    sleep 0.5
    check '! grep -q "opened" ed.txt && title_ends "ask.exr \*$"'
    # a dropped file, asked about; Enter opens it without the changes
    check '"$D" "$wid" 700 400 "$T/other.exr"'
    check 'wait_count "asked before opening $T/other.exr" ed.txt 3 && [[ $(grep -c "asked before opening $T/other.exr" ed.txt) -eq 3 ]]'
    sleep 0.3
    xdotool key Return
    check 'wait_for "opened $T/other.exr" ed.txt && title_ends "other.exr$"'
    check 'cmp -s ask.exr ask-before.exr'
    # with nothing unsaved, a drop opens at once; with changes, Ctrl+S
    # saves them, then opens
    check '"$D" "$wid" 700 400 "$T/ask.exr"'
    check 'wait_for "opened $T/ask.exr" ed.txt && title_ends "ask.exr$"'
    paint
    check 'title_ends "ask.exr \*$"'
    check '"$D" "$wid" 700 400 "$T/other.exr"'
    check 'wait_for "asked before opening $T/other.exr" ed.txt'
    sleep 0.3
    xdotool key ctrl+s
    check 'wait_for "saved $T/ask.exr" ed.txt'
    check '[[ $(grep -c "opened $T/other.exr" ed.txt) -eq 2 ]] && title_ends "other.exr$"'
    check '! cmp -s ask.exr ask-before.exr'
    kill -TERM $ed_pid; wait $ed_pid
    check 'grep -q "nothing unsaved" ed.txt'
    # changes let go on purpose take their recovery file with them; kept
    # (Esc), it stays
    cp d.exr ask.exr
    env STRATA_DIALOG=none "$S" ask.exr --autosave 0.5 >ed.txt 2>&1 &
    ed_pid=$!
    check 'focus_editor'
    sleep 1
    paint
    sleep 1.5 # past the autosave
    check '[[ -e "$STRATA_RECOVERY" ]]'
    check '"$D" "$wid" 700 400 "$T/other.exr"'
    check 'wait_for "asked before opening" ed.txt'
    sleep 0.3
    xdotool key Escape
    sleep 0.3
    check '[[ -e "$STRATA_RECOVERY" ]]'
    check '"$D" "$wid" 700 400 "$T/other.exr"'
    sleep 0.3
    xdotool key Return
    check 'wait_for "opened $T/other.exr" ed.txt'
    check '[[ ! -e "$STRATA_RECOVERY" ]]'
    kill -TERM $ed_pid; wait $ed_pid
    # an earlier session's work, asked about at the next start: Esc keeps it
    # for later, and the start after that asks no more
    cp d.exr rec.exr
    check 'session rec.exr STRATA_DIALOG=none'
    sleep 1
    paint
    check 'title_ends "rec.exr \*$"'
    kill -TERM $ed_pid; wait $ed_pid
    check '[[ -s "$STRATA_RECOVERY" ]] && cmp -s rec.exr d.exr'
    cp "$STRATA_RECOVERY" rec-kept.exr
    check 'session d.exr STRATA_DIALOG=none'
    check 'wait_for "a recovery file from an earlier session is at $STRATA_RECOVERY" ed.txt'
    xdotool key Escape
    sleep 0.5
    kill -TERM $ed_pid; wait $ed_pid
    check '"$X" same rec-kept.exr "$STRATA_RECOVERY"'
    check 'session d.exr STRATA_DIALOG=none'
    sleep 1
    kill -TERM $ed_pid; wait $ed_pid
    check '! grep -q "recovery file from an earlier session" ed.txt'
    # --recover opens it all the same, to be saved where it came from; Q
    # quits and keeps it for later, as it is
    check 'session --recover STRATA_DIALOG=none'
    check 'title_ends "rec.exr \*$"'
    xdotool key ctrl+q
    sleep 0.5
    xdotool key q
    wait $ed_pid
    check '[[ $? -eq 0 ]] && grep -q "kept in the recovery file $STRATA_RECOVERY" ed.txt'
    check '"$X" same rec-kept.exr "$STRATA_RECOVERY" && cmp -s rec.exr d.exr'
    # opened again, it is asked about again; Enter opens it, and its save
    # goes to the map it came from and takes the recovery file with it
    check 'session d.exr STRATA_DIALOG=none'
    check 'wait_for "a recovery file from an earlier session is at $STRATA_RECOVERY" ed.txt'
    xdotool key Return
    check 'title_ends "rec.exr \*$"'
    xdotool key ctrl+s
    check 'wait_for "saved $T/rec.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check '"$X" same rec.exr rec-kept.exr && [[ ! -e "$STRATA_RECOVERY" ]]'
    # D discards it
    cp rec-kept.exr "$STRATA_RECOVERY"
    check 'session d.exr STRATA_DIALOG=none'
    check 'wait_for "a recovery file from an earlier session" ed.txt'
    xdotool key d
    sleep 0.5
    check '[[ ! -e "$STRATA_RECOVERY" ]]'
    kill -TERM $ed_pid; wait $ed_pid
    # the export button (beside open): every export file next to the
    # document, and the relief shader for engines in a folder of its own;
    # the panel and stdout say how many files, and where
    cp d.exr ex.exr
    check 'session ex.exr STRATA_DIALOG=none'
    sleep 1
    xdotool mousemove --window "$wid" 120 606 click 1
    check 'wait_for "exported [0-9]* files beside the map (ex.height.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check '[[ -s ex.height.exr && -s ex.nx.exr && -s ex.ny.exr && -s ex_layer0_normal.png ]]'
    check '[[ -s ex_engine/strata_relief.frag && -s ex_engine/strata_relief.uniforms ]]'
    said=$(sed -n 's/.*exported \([0-9]*\) files.*/\1/p' ed.txt)
    check '[[ $said -eq $(ls ex.height.exr ex.nx.exr ex.ny.exr ex_layer*.png | wc -l) ]]'
    # a map asked for that is not there yet: the panel asks its size (what
    # is typed replaces the size offered; one that is not WxH is refused),
    # Enter makes it and saves it; Esc quits and makes nothing
    check 'session "$T/made.exr" STRATA_DIALOG=none'
    xdotool type --delay 5 "96q"
    xdotool key Return
    sleep 0.5
    check "kill -0 $ed_pid && [[ ! -e made.exr ]]"
    xdotool key BackSpace
    xdotool type --delay 5 "x48"
    xdotool key Return
    check 'wait_for "saved $T/made.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check '"$S" info made.exr | grep -q "size: 96x48"'
    check 'session "$T/notmade.exr" STRATA_DIALOG=none'
    xdotool key Escape
    wait $ed_pid
    check '[[ $? -eq 0 && ! -e notmade.exr ]]'
    # without a window to ask in, it is refused
    run "$S" "$T/notmade.exr" --screenshot x.png --quit
    check '[[ $? -eq 1 && ! -e notmade.exr ]] && grep -q "no such file" err.txt'
    # a crash (SIGKILL: nothing of the editor runs) loses only the last few
    # seconds: a change is in the recovery file once it has settled for 5 s,
    # not at the next minute's autosave
    rm -f "$STRATA_RECOVERY"
    cp d.exr crash.exr
    check 'session crash.exr STRATA_DIALOG=none'
    sleep 1
    paint
    check 'title_ends "crash.exr \*$"'
    sleep 7
    kill -KILL $ed_pid; wait $ed_pid
    check '[[ -s "$STRATA_RECOVERY" ]] && ! "$X" same "$STRATA_RECOVERY" d.exr'
    rm -f "$STRATA_RECOVERY"
    # a drag that starts off the map (in the sky above it) paints where it
    # enters the map
    cp d.exr sky.exr
    check 'session sky.exr STRATA_DIALOG=none'
    sleep 1
    xdotool mousemove --window "$wid" 700 30 mousedown 1
    for y in 100 200 300 400 450 470; do xdotool mousemove --window "$wid" 700 $y; sleep 0.05; done
    xdotool mouseup 1
    check 'title_ends "sky.exr \*$"'
    xdotool key ctrl+s
    check 'wait_for "saved sky.exr" ed.txt'
    kill -TERM $ed_pid; wait $ed_pid
    check '! cmp -s sky.exr d.exr'
else
    note_fail "xdotool is missing (scripts/setup.sh installs it)"
fi

echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
