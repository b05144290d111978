#!/bin/sh
# cli_test.sh TOOL - the command-line tool: exit statuses (0 ok, 1 usage,
# 2 bad data), one-line messages naming the file, no half-written output,
# quality floors that separate the methods, and the streaming reader: the
# same bits through a file, a pipe, a range, any number of workers; reading
# stops once the last poll wanted is out. Needs only POSIX sh tools (no ffmpeg).
TOOL=${1:-build/spikerecon}
T=$(mktemp -d)
WRITER=
trap 'if [ -n "$WRITER" ]; then kill "$WRITER" 2>/dev/null; fi; rm -rf "$T"' EXIT
. "$(dirname "$0")/cli_common.sh" # pass, fail; expect, check, same
size() { wc -c <"$1" | tr -d ' '; }

# a scene to simulate from: the demo writes one (its left column is the ground truth)
# CMD --help: the command's usage on stdout, status 0, nothing on stderr, no
# work done (demo writes no picture); every command `spikerecon help` lists
tool_abs=$(cd "$(dirname "$TOOL")" && pwd)/$(basename "$TOOL")
for c in $("$TOOL" help | sed -n 's/^  spikerecon \([a-z]*\).*/\1/p' | sort -u); do
    (cd "$T" && "$tool_abs" "$c" --help) >"$T/help.out" 2>"$T/help.err"; st=$?
    check "$c --help: status 0 ($st), usage on stdout, stderr empty" \
        test "$st" -eq 0 -a -s "$T/help.out" -a ! -s "$T/help.err"
    check "$c --help: starts with its usage line" test "$(head -c $((19 + ${#c})) "$T/help.out")" = "usage: spikerecon $c "
done
check "demo --help wrote no picture" test ! -e "$T/demo.png"
expect 0 "wrote" -- "$TOOL" demo -o "$T/demo.png"
check "demo png exists" test -s "$T/demo.png"
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 60 --vx 0.5 --seed 3 -o "$T/s.dat" --gt-at 10,30 --gt-prefix "$T/gt_"
check "simulate: 60 frames of 400x160" test "$(size "$T/s.dat")" -eq $((60 * 400 * 160 / 8))
check "simulate: ground truth written" test -s "$T/gt_30.png"
check "simulate: no temporary files" test -z "$(ls -A "$T" | grep '\.tmp$')"
expect 0 "60 frames" -- "$TOOL" info "$T/s.dat" -W 400 -H 160
expect 0 "hot pixels" -- "$TOOL" info "$T/s.dat" -W 400 -H 160
"$TOOL" info "$T/s.dat" -W 400 -H 160 | sed 1d >"$T/info_file"
"$TOOL" info - -W 400 -H 160 <"$T/s.dat" | sed 1d >"$T/info_pipe"
check "info: the same statistics through stdin" same "$T/info_file" "$T/info_pipe"
expect 0 "" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --window 21 --rate 0.6 --at 30 -o "$T/r.png" --gt "$T/gt_30.png"
check "reconstruct: png written" test -s "$T/r.png"
expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfi --rate 0.6 --at 30 -o "$T/r.png" --gt "$T/gt_30.png"
expect 0 "5 / 5 frames" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --from 10 --to 50 --step 10 -o "$T/f_%03d.png"
check "range: five files" test "$(ls "$T" | grep -c '^f_0[1-5]0\.png$')" -eq 5
expect 0 "automatic exposure: white = " -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/auto.png"
check "automatic exposure: said once" test "$(grep -c 'automatic exposure' "$T/err")" -eq 1
expect 0 "reconstruct (mahtf): 3 / 3 frames (100%)" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 20 --to 22 -o "$T/mr_%02d.png"
check "mahtf range: three files" test "$(ls "$T" | grep -c '^mr_2[0-2]\.png$')" -eq 3
check "range: exposure said once, on a line of its own" test "$(grep -c '^reconstruct: automatic exposure' "$T/err")" -eq 1
# frames whose W*H is not a multiple of 8 are padded to whole bytes: 250x6 is 188 bytes a frame
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 250 -H 6 --frames 50 --seed 3 -o "$T/pad.dat" --gt-at 25 --gt-prefix "$T/pad_gt_"
check "simulate 250x6: 188 bytes a frame" test "$(size "$T/pad.dat")" -eq $((50 * 188))
expect 0 "250 x 6 pixels, 50 frames" -- "$TOOL" info "$T/pad.dat" -W 250 -H 6
for o in vertical none rot180; do # each orientation written, read back, reconstructed to the same bits
    expect 0 "" -- "$TOOL" simulate "$T/demo.png" -W 250 -H 6 --frames 50 --seed 3 --flip $o -o "$T/pad_$o.dat"
    expect 0 "" -- "$TOOL" reconstruct "$T/pad_$o.dat" -W 250 -H 6 --flip $o --method tfp --rate 0.6 --at 25 -o "$T/pad_$o.png"
done
check "padded frames: the same image in every orientation" same "$T/pad_vertical.png" "$T/pad_none.png"
check "padded frames: rotate 180 too" same "$T/pad_vertical.png" "$T/pad_rot180.png"
check "padded frames: orientations store different bytes" test "$(cmp -s "$T/pad_vertical.dat" "$T/pad_rot180.dat"; echo $?)" -eq 1
expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --stf-radius 4 --ltf-interval 6 --ltf-radius 2 --local-window 15 \
    --block 6 --ridge 2 --occlusion 0 --stf-sigma 1.5 --interp bicubic --prelim spikes --no-shortcuts --search 30 --tfi-m 2 \
    --window 30 --rate 0.6 --at 30 -o "$T/m.png" --gt "$T/gt_30.png"

# --debug-map: an RGB PNG of the frame's decisions and a line of their counts; one MAHTF frame only; never
# replaces an input or the output
expect 0 "poll 30: moving everywhere, 5 flows; blocks: " -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --rate 0.6 --at 30 -o "$T/dm.png" --debug-map "$T/map.png"
check "debug map: written, RGB" test "$(od -An -j25 -N1 -tu1 "$T/map.png" | tr -d ' ')" -eq 2
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 60 --seed 3 -o "$T/still.dat"
expect 0 "poll 30: static, 1 flow; blocks: 0 agreed" -- "$TOOL" reconstruct "$T/still.dat" -W 400 -H 160 --rate 0.6 --at 30 -o "$T/dm.png" --debug-map "$T/map.png"
# a lamp's flicker (simulate --flicker): the knots' light is matched, and says so; not with --light-match off
# (still: static once the light is matched; moving: every knot's flow solved again)
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 140 --seed 3 --flicker 0.3 --flicker-period 200 -o "$T/lamp.dat"
expect 0 "poll 100: static, 2 flows (1 solved again, the light matched); blocks: " -- "$TOOL" reconstruct "$T/lamp.dat" -W 400 -H 160 --rate 0.6 --at 100 -o "$T/dm.png" --debug-map "$T/map.png"
expect 0 "poll 100: moving everywhere, 5 flows; blocks: " -- "$TOOL" reconstruct "$T/lamp.dat" -W 400 -H 160 --rate 0.6 --at 100 --light-match off -o "$T/dm.png" --debug-map "$T/map.png"
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 140 --seed 3 --vx 0.3 --flicker 0.3 -o "$T/lampm.dat"
expect 0 "poll 100: moving everywhere, 10 flows (5 solved again, the light matched); blocks: " -- "$TOOL" reconstruct "$T/lampm.dat" -W 400 -H 160 --rate 0.6 --at 100 -o "$T/dm.png" --debug-map "$T/map.png"
expect 0 "poll 30: moving everywhere, 13 flows, motion refined; blocks: " -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --rate 0.6 --at 30 --preset quality -o "$T/dm.png" --debug-map "$T/map.png"
"$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --rate 0.6 --at 30 -o "$T/dm.png" --debug-map "$T/map.png" --quiet 2>"$T/quiet_err"
check "debug map: no counts with --quiet" test ! -s "$T/quiet_err"
expect 1 "--debug-map shows one MAHTF frame" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --at 30 -o "$T/dm.png" --debug-map "$T/map2.png"
expect 1 "--debug-map shows one MAHTF frame" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 20 --to 22 -o "$T/dm_%02d.png" --debug-map "$T/map2.png"
expect 1 "not replaced" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 30 -o "$T/dm.png" --debug-map "$T/gt_30.png" --gt "$T/gt_30.png"
check "debug map: nothing written when refused" test ! -e "$T/map2.png"

# --- quality floors: 60 polls of a scene moving 0.5 px per poll, poll 30 ------
# Measured (PSNR against the ground truth, dB): mahtf 27.29, fast 26.99,
# balanced 27.29, quality 27.37 (27.27 and 27.47 before the presets' adaptive
# stages), stf 26.22, ltf 25.28; tfi 22.16, tfp-13 21.94,
# tfp-41 18.73. Each floor is about 1 dB below its method, and above every
# baseline, so a floor tells the motion-aligned filters from the window average.
psnr() { # psnr ARGS...: the PSNR reconstruct prints for poll 30 (empty on failure)
    "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --rate 0.6 --at 30 -o "$T/q.png" --gt "$T/gt_30.png" "$@" 2>/dev/null |
        sed -n 's/.*PSNR \([0-9.]*\) dB.*/\1/p'
}
at_least() { awk -v g="$1" -v f="$2" 'BEGIN { exit !(g != "" && g + 0 >= f + 0) }'; }
below() { awk -v g="$1" -v f="$2" 'BEGIN { exit !(g != "" && g + 0 < f + 0) }'; }
tfp41=$(psnr --method tfp --window 41); tfp13=$(psnr --method tfp --window 13); tfi=$(psnr --method tfi)
while read -r name floor args; do
    # shellcheck disable=SC2086
    got=$(psnr $args)
    check "floor: $name gives $got dB, floor $floor" at_least "$got" "$floor"
    check "floor: $name floor $floor is above TFP-41 ($tfp41 dB)" below "$tfp41" "$floor"
    check "floor: $name floor $floor is above TFP-13 ($tfp13 dB)" below "$tfp13" "$floor"
    check "floor: $name floor $floor is above TFI ($tfi dB)" below "$tfi" "$floor"
done <<'FLOORS'
mahtf 26.2 --method mahtf
fast 26.0 --preset fast
balanced 26.2 --preset balanced
quality 26.4 --preset quality
stf 25.2 --method stf
ltf 24.2 --method ltf
FLOORS

# --- the same bits whatever the path -----------------------------------------
# --workers: 1 (no threads) and 2 give identical images
for m in mahtf tfi stf; do
    "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method $m --rate 0.6 --at 30 --workers 1 -o "$T/w1.png" 2>/dev/null
    "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method $m --rate 0.6 --at 30 --workers 2 -o "$T/w2.png" 2>/dev/null
    check "workers: $m, 1 and 2 workers give the same PNG" same "$T/w1.png" "$T/w2.png"
done
# a long file (3,000 polls of 96x64): --at through the file (a seek) and
# through a pipe (read and discard) give the same PNG; frame T of a range is --at T
expect 0 "3000 / 3000 polls" -- "$TOOL" simulate "$T/demo.png" -W 96 -H 64 --frames 3000 --vx 0.3 --vy 0.1 --seed 5 -o "$T/long.dat"
F=$((96 * 64 / 8))
check "long file: 3000 frames written" test "$(size "$T/long.dat")" -eq $((3000 * F))
L="-W 96 -H 64"
for m in mahtf tfi tfp ltf; do
    # shellcheck disable=SC2086
    "$TOOL" reconstruct "$T/long.dat" $L --method $m --at 2000 -o "$T/a.png" 2>/dev/null
    # shellcheck disable=SC2086
    cat "$T/long.dat" | "$TOOL" reconstruct - $L --method $m --at 2000 -o "$T/b.png" 2>/dev/null
    check "stream: $m --at 2000, file and stdin give the same PNG" same "$T/a.png" "$T/b.png"
    # shellcheck disable=SC2086
    "$TOOL" reconstruct "$T/long.dat" $L --method $m --rate 0.6 --at 2000 -o "$T/c.png" 2>/dev/null
    # shellcheck disable=SC2086
    "$TOOL" reconstruct "$T/long.dat" $L --method $m --rate 0.6 --from 1990 --to 2010 --step 5 -o "$T/d_%d.png" 2>/dev/null
    check "stream: $m frame 2000 of a range is --at 2000" same "$T/c.png" "$T/d_2000.png"
    # shellcheck disable=SC2086
    cat "$T/long.dat" | "$TOOL" reconstruct - $L --method $m --rate 0.6 --from 1990 --to 2010 --step 5 -o "$T/e_%d.png" 2>/dev/null
    check "stream: $m frame 2000 of a range through stdin is --at 2000" same "$T/c.png" "$T/e_2000.png"
    rm -f "$T"/d_*.png "$T"/e_*.png
done
# the last polls of a stream (ready once it ended), through the file and stdin
"$TOOL" reconstruct "$T/long.dat" $L --rate 0.6 --at 2999 -o "$T/a.png" 2>/dev/null
"$TOOL" reconstruct - $L --rate 0.6 --at 2999 -o "$T/b.png" <"$T/long.dat" 2>/dev/null
check "stream: the last poll, file and stdin give the same PNG" same "$T/a.png" "$T/b.png"
# reading stops once the last poll wanted is out: a pipe that gives 200 of the
# 3,000 frames and then blocks for 20 s is enough for --at 10 (well within 10 s)
mkfifo "$T/fifo"
{ head -c $((200 * F)) "$T/long.dat"; exec sleep 20; } >"$T/fifo" &
WRITER=$!
# shellcheck disable=SC2086
expect 0 "" -- timeout 10 "$TOOL" reconstruct - $L --at 10 -o "$T/p10.png" <"$T/fifo"
kill "$WRITER" 2>/dev/null; WRITER=
# shellcheck disable=SC2086
"$TOOL" reconstruct "$T/long.dat" $L --at 10 -o "$T/f10.png" 2>/dev/null
check "stream: --at 10 from a blocking pipe is --at 10 of the file" same "$T/p10.png" "$T/f10.png"
# info streams too: 20,000 polls of 64x64, through the file and stdin
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 64 -H 64 --frames 20000 --seed 2 -o "$T/i20k.dat"
expect 0 "20000 frames" -- "$TOOL" info "$T/i20k.dat" -W 64 -H 64
expect 0 "20000 frames" -- sh -c "cat '$T/i20k.dat' | '$TOOL' info - -W 64 -H 64"
rm -f "$T/i20k.dat"

# --- one YUV4MPEG2 video: a file, or stdout ------------------------------------
HDR=$(printf 'YUV4MPEG2 W400 H160 F25:1 Ip A1:1 Cmono\n' | wc -c | tr -d ' ')
expect 0 "10 / 10 frames" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --rate 0.6 --from 10 --to 19 -o "$T/v.y4m"
check "y4m: header + 10 frames of FRAME and 400x160 bytes" test "$(size "$T/v.y4m")" -eq $((HDR + 10 * (6 + 400 * 160)))
check "y4m: the header line" test "$(head -n 1 "$T/v.y4m")" = "YUV4MPEG2 W400 H160 F25:1 Ip A1:1 Cmono"
check "y4m: FRAME after the header" test "$(od -A n -c -j "$HDR" -N 6 "$T/v.y4m" | tr -d ' ')" = 'FRAME\n'
check "y4m: FRAME before the last frame" \
    test "$(od -A n -c -j $((HDR + 9 * (6 + 400 * 160))) -N 6 "$T/v.y4m" | tr -d ' ')" = 'FRAME\n'
"$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --rate 0.6 --from 10 --to 19 -o - >"$T/v2.y4m" 2>"$T/err"
check "y4m: -o - writes the same video to stdout" same "$T/v.y4m" "$T/v2.y4m"
cat "$T/s.dat" | "$TOOL" reconstruct - -W 400 -H 160 --method tfp --rate 0.6 --from 10 --to 19 -o - 2>/dev/null >"$T/v3.y4m"
check "y4m: stdin to stdout, the same video" same "$T/v.y4m" "$T/v3.y4m"
expect 0 "" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --rate 0.6 --at 12 --fps 40 -o "$T/one.y4m"
check "y4m: one frame, --fps in the header" test "$(head -n 1 "$T/one.y4m")" = "YUV4MPEG2 W400 H160 F40:1 Ip A1:1 Cmono" -a \
    "$(size "$T/one.y4m")" -eq $((HDR + 6 + 400 * 160))
# a failing video leaves no file, and an earlier file of that name untouched
expect 2 "beyond the last poll 59" -- sh -c "cat '$T/s.dat' | '$TOOL' reconstruct - -W 400 -H 160 --method tfp --from 40 --to 70 -o '$T/bad.y4m'"
check "y4m: a failed run through stdin leaves no file" test ! -e "$T/bad.y4m" -a -z "$(ls -A "$T" | grep '\.tmp$')"
echo "an older video" >"$T/old.y4m"
expect 2 "beyond the last poll 59" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 40 --to 70 -o "$T/old.y4m"
expect 2 "beyond the last poll 59" -- sh -c "cat '$T/s.dat' | '$TOOL' reconstruct - -W 400 -H 160 --method tfp --from 40 --to 70 -o '$T/old.y4m'"
check "y4m: a failed run leaves the older file as it was" test "$(cat "$T/old.y4m")" = "an older video" -a -z "$(ls -A "$T" | grep '\.tmp$')"
expect 1 "cannot be used with -o -" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 30 -o - --gt "$T/gt_30.png"
check "y4m: nothing on stdout after a refused -o -" test ! -s "$T/out"

# the dependency-free example program
MINIMAL=$(dirname "$TOOL")/minimal
if [ -x "$MINIMAL" ]; then
    expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 250 --frames 50 -o "$T/pku.dat"
    expect 0 "poll 25 written" -- "$MINIMAL" "$T/pku.dat" 25 "$T/m.pgm"
    check "minimal: a 400x250 PGM" test "$(size "$T/m.pgm")" -eq $((100000 + 15))
    expect 2 "out of range" -- "$MINIMAL" "$T/pku.dat" 50 "$T/m2.pgm"
    check "minimal: no PGM after a failure" test ! -e "$T/m2.pgm" -a -z "$(ls -A "$T" | grep '\.tmp$')"
    expect 0 "poll 25 written" -- "$MINIMAL" "$T/pku.dat" 25 "$T/m3.pgm" mahtf
    expect 1 "usage: minimal FILE.dat POLL OUT.pgm" -- "$MINIMAL" "$T/pku.dat"
    expect 1 "usage: minimal FILE.dat POLL OUT.pgm" -- "$MINIMAL" "$T/pku.dat" 25 "$T/m4.pgm" magic
    expect 2 "" -- "$MINIMAL" "$T/nothing.dat" 25 "$T/m5.pgm"
fi

# bad usage: exit 1
expect 1 "usage" -- "$TOOL"
expect 1 "unknown command" -- "$TOOL" frobnicate
expect 1 "usage" -- "$TOOL" info
expect 1 "unknown option" -- "$TOOL" info "$T/s.dat" --bogus
expect 1 "is not a whole number" -- "$TOOL" info "$T/s.dat" -W abc
expect 1 "is not one of" -- "$TOOL" info "$T/s.dat" --flip sideways
expect 1 "is not one of" -- "$TOOL" reconstruct "$T/s.dat" --method magic --at 1 -o "$T/x.png"
expect 1 "is not one of fast, balanced, quality" -- "$TOOL" reconstruct "$T/s.dat" --preset turbo --at 1 -o "$T/x.png"
expect 1 "is not a whole number" -- "$TOOL" reconstruct "$T/s.dat" --ltf-radius 99 --at 1 -o "$T/x.png"
expect 1 "'65' is not a whole number in [0, 64]" -- "$TOOL" reconstruct "$T/s.dat" --workers 65 --at 1 -o "$T/x.png"
expect 1 "pattern" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 1 --to 5 -o "$T/x.png"
expect 1 "usage" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 -o "$T/x.png"
expect 1 "after --to" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 9 --to 5 -o "$T/x_%d.png"
expect 1 "needs a value" -- "$TOOL" simulate "$T/demo.png" -o
expect 1 "not below --frames" -- "$TOOL" simulate "$T/demo.png" -o "$T/y.dat" --frames 10 --gt-at 10
expect 1 "is not a number" -- "$TOOL" simulate "$T/demo.png" -o "$T/y.dat" --rate 2
check "no output after usage errors" test ! -e "$T/x.png" -a ! -e "$T/y.dat"
# nothing the user gave is replaced
cp "$T/s.dat" "$T/keep.dat"
expect 1 "is the spike file being read" -- "$TOOL" reconstruct "$T/keep.dat" -W 400 -H 160 --at 5 -o "$T/keep.dat"
expect 1 "is the ground truth" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/gt_30.png" --gt "$T/gt_30.png"
expect 1 "is the input image" -- "$TOOL" simulate "$T/demo.png" -o "$T/demo.png" --frames 5
check "inputs untouched" same "$T/s.dat" "$T/keep.dat"
check "demo.png untouched" test "$(size "$T/demo.png")" -gt 10000
echo "mine" >"$T/mine.png.tmp"
expect 0 "" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/mine.png"
check "a file of the user's named NAME.tmp is left alone" test "$(cat "$T/mine.png.tmp")" = "mine" -a -s "$T/mine.png"
rm -f "$T/mine.png.tmp"

# bad data: exit 2, naming the file
expect 2 "nothing.dat: cannot read" -- "$TOOL" info "$T/nothing.dat"
head -c 30000 "$T/s.dat" > "$T/cut.dat"
expect 2 "cut.dat: size is not a whole number of 8000-byte frames" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160
expect 2 "6000 bytes left over" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160
expect 0 "3 frames" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160 --keep-whole-frames
expect 2 "stdin: size is not a whole number of 8000-byte frames" -- sh -c "cat '$T/cut.dat' | '$TOOL' info - -W 400 -H 160"
expect 0 "3 frames" -- sh -c "cat '$T/cut.dat' | '$TOOL' info - -W 400 -H 160 --keep-whole-frames"
head -c 100 "$T/s.dat" > "$T/tiny.dat"
expect 2 "less than one 8000-byte frame" -- "$TOOL" info "$T/tiny.dat" -W 400 -H 160
: > "$T/empty.dat"
expect 2 "no frames" -- "$TOOL" info "$T/empty.dat"
expect 2 "beyond the last poll" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 60 -o "$T/z.png"
expect 2 "stdin: poll 60 is beyond the last poll 59" -- sh -c "cat '$T/s.dat' | '$TOOL' reconstruct - -W 400 -H 160 --at 60 -o '$T/z.png'"
expect 2 "stdin: poll 70 is beyond the last poll 59" -- sh -c "cat '$T/s.dat' | '$TOOL' reconstruct - -W 400 -H 160 --method tfp --from 50 --to 70 -o '$T/z_%d.png'"
check "stdin range past the end: the frames written are removed" test -z "$(ls "$T" | grep '^z_')"
expect 2 "stdin: size is not a whole number" -- sh -c "head -c 300000 '$T/s.dat' | '$TOOL' reconstruct - -W 400 -H 160 --method tfp --from 0 --to 36 -o '$T/z_%d.png'"
check "stdin range, truncated: the frames written are removed" test -z "$(ls "$T" | grep '^z_')"
expect 2 "cannot read image" -- "$TOOL" simulate "$T/s.dat" -o "$T/y.dat"
expect 2 "cannot write" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/no/such/dir/z.png"
expect 2 "cannot write" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/no/such/dir/z.y4m"
expect 2 "cannot write" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 5 -o "$T/no/such/dir/y.dat"
expect 2 "g1.png: cannot write: No such file or directory" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 5 -o "$T/y.dat" --gt-at 1 --gt-prefix "$T/no/dir/g"
expect 2 "ground truth is" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/z.png" --gt "$T/demo.png"
check "no output after data errors" test ! -e "$T/z.png" -a ! -e "$T/y.dat"
check "no temporary files left" test -z "$(find "$T" -name '*.tmp')"

for extra in tests/cli_*_test.sh; do # the parts' own CLI tests
    case "$extra" in tests/cli_data_*|tests/cli_test.sh) continue;; esac  # cli_data_*: make test-data
    [ -f "$extra" ] || continue
    if sh "$extra" "$TOOL"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $extra"; fi
done
echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
