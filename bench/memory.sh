#!/bin/sh
# memory.sh TOOL [DIR] - peak resident memory and wall time of the tool on
# long recordings (make bench-memory): files of 20,000 polls at 400x250 and
# 512x512 (a rotating textured scene, so every poll has motion), against the
# same requests on 301-poll files. Each figure is what /usr/bin/time -v
# reports (maximum resident set size, elapsed wall time) for one process, the
# median of 3 runs (simulate: the one run that makes the long file); the
# files are read once first so they come from the page cache. Needs
# /usr/bin/time (Debian: time) and about 1 GB in DIR; takes about 5 minutes.
set -eu
TOOL=${1:-build/spikerecon}
DIR=${2:-build/memory}
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "memory.sh: $TIME not found (Debian: apt-get install time)" >&2; exit 1; }
mkdir -p "$DIR"

# a 600x600 textured scene (binary PGM, stb_image reads it): gradient, bars, noise
scene="$DIR/scene.pgm"
if [ ! -s "$scene" ]; then
    awk 'BEGIN { srand(7); printf "P5\n600 600\n255\n";
         for (y = 0; y < 600; y++) for (x = 0; x < 600; x++) {
             g = 60 + 0.2 * x + 40 * sin(x * 0.09) * cos(y * 0.07) + 25 * ((int(x / 9) + int(y / 9)) % 2) + 10 * rand();
             printf "%c", (g < 1 ? 1 : (g > 250 ? 250 : int(g))) } }' > "$scene"
fi

# median of three runs of a command: "seconds kilobytes"
measure() {
    for i in 1 2 3; do
        "$TIME" -f "%e %M" -o "$DIR/time.txt" "$@" > /dev/null 2> "$DIR/err.txt" || { cat "$DIR/err.txt" >&2; exit 1; }
        cat "$DIR/time.txt"
    done | sort -n | sed -n 2p
}
row() { # row LABEL command...
    label=$1; shift
    set -- $(measure "$@")
    printf '%-58s %8.2f s %8.1f MB\n' "$label" "$1" "$(echo "$2" | awk '{ print $1 / 1024 }')"
}

echo "peak RSS and wall time, median of 3 runs ($(nproc) cores); method: the default (MAHTF balanced, one worker per core)"
for size in 400x250 512x512; do
    w=${size%x*}; h=${size#*x}
    long="$DIR/long_$size.dat"; short="$DIR/short_$size.dat"
    rm -f "$long"
    # simulate is measured once: it makes the long file the other rows read
    "$TIME" -f "%e %M" -o "$DIR/time.txt" "$TOOL" simulate "$scene" -W "$w" -H "$h" --frames 20000 --rot 0.01 --seed 1 -o "$long" 2> /dev/null
    set -- $(cat "$DIR/time.txt")
    sim_row=$(printf '%-58s %8.2f s %8.1f MB' "simulate --frames 20000 (one run)" "$1" "$(echo "$2" | awk '{ print $1 / 1024 }')")
    if [ ! -s "$short" ]; then "$TOOL" simulate "$scene" -W "$w" -H "$h" --frames 301 --rot 0.01 --seed 1 -o "$short" 2> /dev/null; fi
    cat "$long" "$short" > /dev/null
    echo "-- $size: 20,000 polls ($(du -m "$long" | cut -f1) MB) and 301 polls"
    echo "$sim_row"
    row "reconstruct --at 10000 (20,000 polls)" "$TOOL" reconstruct "$long" -W "$w" -H "$h" --at 10000 -o "$DIR/a.png"
    row "reconstruct --at 150 (301 polls)" "$TOOL" reconstruct "$short" -W "$w" -H "$h" --at 150 -o "$DIR/b.png"
    row "reconstruct --from 10000 --to 10029 (20,000 polls)" "$TOOL" reconstruct "$long" -W "$w" -H "$h" --from 10000 --to 10029 -o "$DIR/r_%02d.png"
    row "info (20,000 polls)" "$TOOL" info "$long" -W "$w" -H "$h"
done
rm -f "$DIR"/r_*.png "$DIR/a.png" "$DIR/b.png"
