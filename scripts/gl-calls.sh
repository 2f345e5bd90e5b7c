#!/usr/bin/env bash
# Counts the GL calls of an editor session that make a frame wait for the
# GPU, frame by frame: apitrace records every GL call of
#   strata MAP --replay STROKES --quit
# and the counts are made per swap. A painted frame is one that shows the
# view (a blit of it to the window); the frames of the loading screen are
# counted apart.
#
#   scripts/gl-calls.sh STRATA MAP STROKES [TRACE]
#
# Prints one line per frame, then the most of each count over the painted
# frames, as `painted_max finish=N blocking_queries=N client_reads=N gets=N`:
#   finish            glFinish
#   blocking_queries  glGetQueryObject* of a result not known to be there
#                     (no QUERY_RESULT_AVAILABLE of 1 for that query before)
#   client_reads      glReadPixels into client memory (no pixel pack buffer)
#   gets              glGet* calls of any kind
# Needs apitrace (Debian's apitrace) and a display (DISPLAY).
set -euo pipefail
S=${1:?usage: gl-calls.sh STRATA MAP STROKES [TRACE]}
MAP=${2:?usage: gl-calls.sh STRATA MAP STROKES [TRACE]}
STROKES=${3:?usage: gl-calls.sh STRATA MAP STROKES [TRACE]}
TRACE=${4:-$(mktemp -u /tmp/strata-gl-XXXXXX.trace)}
command -v apitrace >/dev/null || { echo "gl-calls.sh: apitrace is missing" >&2; exit 2; }
[[ -n ${DISPLAY:-} ]] || { echo "gl-calls.sh: no DISPLAY: the editor would render headlessly" >&2; exit 2; }
rm -f "$TRACE"
LOG=$(mktemp /tmp/strata-gl-XXXXXX.log)
trap 'rm -f "$LOG"' EXIT
# apitrace preloads its GL wrapper, which a sanitized build's runtime must
# be told to accept (and the wrapper's own allocations are no leak of strata's)
ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}verify_asan_link_order=0:detect_leaks=0" \
    apitrace trace -o "$TRACE" "$S" "$MAP" --replay "$STROKES" --quit >"$LOG" 2>&1 ||
    { echo "gl-calls.sh: the traced session failed (exit $?): $(tail -3 "$LOG" | tr '\n' ' ')" >&2;
      exit 1; }
[[ -s $TRACE ]] || { echo "gl-calls.sh: apitrace wrote no trace" >&2; exit 1; }
apitrace dump --color=never "$TRACE" 2>/dev/null | awk '
function flush(   painted) {
    painted = blits > 0
    printf "frame %d %s: calls=%d finish=%d blocking_queries=%d client_reads=%d pbo_reads=%d gets=%d\n",
        frame, painted ? "painted" : "loading", calls, finish, blocking, client, pbo, gets
    if (painted) {
        frames++
        if (finish > mf) mf = finish
        if (blocking > mb) mb = blocking
        if (client > mc) mc = client
        if (gets > mg) mg = gets
    }
    frame++
    calls = finish = blocking = client = pbo = gets = blits = 0
}
BEGIN { frame = 1; pack = 0 }
$2 ~ /^gl/ {
    name = $2; sub(/\(.*/, "", name)
    if (name ~ /SwapBuffers$/) { flush(); next }
    calls++
    if (name == "glFinish") finish++
    if (name == "glBlitFramebuffer") blits++
    if (name ~ /^glGet/) gets++
    if (name == "glBindBuffer" && $0 ~ /GL_PIXEL_PACK_BUFFER/) {
        match($0, /buffer = [0-9]+/); pack = substr($0, RSTART + 9, RLENGTH - 9) + 0
    }
    if (name == "glReadPixels") { if (pack) pbo++; else client++ }
    if (name ~ /^glGetQueryObject/) {
        match($0, /id = [0-9]+/); id = substr($0, RSTART + 5, RLENGTH - 5)
        if ($0 ~ /GL_QUERY_RESULT_AVAILABLE/) {
            ready[id] = $0 ~ /params = &1\)/
        } else if ($0 ~ /GL_QUERY_RESULT[,)]/) {
            if (!ready[id]) blocking++
            ready[id] = 0
        }
    }
}
END {
    if (calls) flush()
    printf "painted_frames %d\n", frames
    printf "painted_max finish=%d blocking_queries=%d client_reads=%d gets=%d\n", mf, mb, mc, mg
}'
