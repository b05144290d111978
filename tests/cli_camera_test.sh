#!/bin/sh
# cli_camera_test.sh TOOL - `spikerecon camera` (a build with hidapi) on
# replayed captures, read through the library's transport interface
# (--replay): a raw tagged capture with garbage and a lost byte is recorded
# exactly as expected (tests/camera_rawgen.c writes both); a plain .dat
# replayed is recorded byte for byte; the preview's bounded queue drops
# frames from the preview only, counted (with --stall-preview the preview
# starts once the recording ended, so exactly FRAMES - QUEUE are dropped and
# the last image is the reconstruction of poll QUEUE-1 of those frames);
# Ctrl-C (SIGINT) ends a recording from a FIFO with a valid file of every
# frame received; --seconds ends a recording from a FIFO that stays open; a
# missing device is status 2 with a clear message and no file. No timing
# thresholds: waits end on a condition (or fail after 30 s).
TOOL=${1:-build/spikerecon}
CC=${CC:-cc}
T=$(mktemp -d)
PID=
trap 'if [ -n "$PID" ]; then kill "$PID" 2>/dev/null; fi; rm -rf "$T"' EXIT
. "$(dirname "$0")/cli_common.sh" # pass/fail, expect, check, same
size() { wc -c <"$1" | tr -d ' '; }

"$TOOL" camera --list >"$T/out" 2>&1
if grep -q "unknown command 'camera'" "$T/out"; then
    echo "cli_camera_test: this build has no camera command (no hidapi; make CAMERA=1): skipped"
    exit 0
fi
$CC -std=c99 -O1 tests/camera_rawgen.c -o "$T/rawgen" || { echo "FAIL: cannot build tests/camera_rawgen.c"; exit 1; }
F=12500 # bytes of a stored 400x250 frame

# a missing device: status 2, one clear line, nothing written
expect 2 "camera: no camera: cannot open HID device 0000:0000" -- "$TOOL" camera --vid 0 --pid 0 --record "$T/none.dat" --preview "$T/none.png"
check "missing device: no file left" test -z "$(ls "$T" | grep '^none')"
expect 0 "" -- "$TOOL" camera --list
expect 1 "usage" -- "$TOOL" camera --replay "$T/x.bin"
expect 1 "usage" -- "$TOOL" camera --record "$T/x.dat"
expect 1 "not a hex USB id" -- "$TOOL" camera --vid 12345 --pid 1 --record "$T/x.dat"
expect 2 "cannot read" -- "$TOOL" camera --replay "$T/missing.bin" --record "$T/x.dat"
check "unreadable replay: no file left" test ! -e "$T/x.dat" -a -z "$(find "$T" -name '.spikerecon-*.tmp')"

# a raw tagged capture: every surviving frame recorded, exactly
"$T/rawgen" "$T/raw.bin" 300 "$T/expected.dat"
expect 0 "recorded 300 frames" -- "$TOOL" camera --replay "$T/raw.bin" --record "$T/rec.dat" --preview "$T/p.png" --rate 0.6
check "raw replay: the recording is the 300 surviving frames, byte for byte" same "$T/rec.dat" "$T/expected.dat"
check "raw replay: the loss was seen (2 resyncs: the garbage and the lost byte)" grep -q "resyncs 2," "$T/out"
check "raw replay: a preview image" test -s "$T/p.png"
check "raw replay: preview frames offered = frames recorded" grep -q "of 300 frames dropped from the preview" "$T/out"
expect 0 "300 frames" -- "$TOOL" info "$T/rec.dat"

# the bounded queue: the preview held back until the end takes the first 40
# frames; the other 260 are dropped from the preview, none from the recording
expect 0 "260 of 300 frames dropped from the preview (its queue holds 40)" -- \
    "$TOOL" camera --replay "$T/raw.bin" --record "$T/rec2.dat" --preview "$T/p2.png" --queue 40 --stall-preview --method tfp --rate 0.6
check "queue full: the recording still has every frame" same "$T/rec2.dat" "$T/expected.dat"
check "queue full: the last preview is poll 39" grep -q "(last: poll 39)" "$T/out"
head -c $((40 * F)) "$T/expected.dat" >"$T/first40.dat"
"$TOOL" reconstruct "$T/first40.dat" --method tfp --rate 0.6 --at 39 -o "$T/ref39.png" 2>/dev/null
check "queue full: the preview image is reconstruct --at 39 of the first 40 frames" same "$T/p2.png" "$T/ref39.png"
# the preview's format by its extension, as reconstruct's -o: the last PGM is reconstruct --at 39's
expect 0 "" -- "$TOOL" camera --replay "$T/raw.bin" --record "$T/rec4.dat" --preview "$T/p4.pgm" --queue 40 --stall-preview --method tfp --rate 0.6
"$TOOL" reconstruct "$T/first40.dat" --method tfp --rate 0.6 --at 39 -o "$T/ref39.pgm" 2>/dev/null
check "a .pgm preview is reconstruct --at 39 -o .pgm" same "$T/p4.pgm" "$T/ref39.pgm"
expect 1 "an image replaced in place" -- "$TOOL" camera --replay "$T/raw.bin" --preview "$T/p.y4m"
expect 1 "the extension gives the format" -- "$TOOL" camera --replay "$T/raw.bin" --preview "$T/p.jpg"
# a preview of every frame with MAHTF: whatever it drops, the recording is whole
expect 0 "recorded 300 frames" -- "$TOOL" camera --replay "$T/raw.bin" --record "$T/rec3.dat" --preview "$T/p3.png" --preview-ms 0 \
    --queue 2 --method mahtf --preset fast --rate 0.6
check "slow preview: the recording has every frame" same "$T/rec3.dat" "$T/expected.dat"
dropped=$(sed -n 's/.* \([0-9]*\) of 300 frames dropped from the preview.*/\1/p' "$T/out")
check "slow preview: drops are reported ($dropped)" test -n "$dropped"

# a plain .dat (no row tags) replayed: recorded byte for byte
"$TOOL" demo -o "$T/demo.png" >/dev/null 2>&1
"$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 120 --vx 0.3 --seed 4 -o "$T/s.dat" >/dev/null 2>&1
expect 0 "recorded 120 frames" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/srec.dat"
check "plain replay: the recording is the file" same "$T/srec.dat" "$T/s.dat"
expect 0 "recorded 50 frames" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/s50.dat" --frames 50
head -c $((50 * 8000)) "$T/s.dat" >"$T/s50_want.dat"
check "--frames 50: the first 50 frames" same "$T/s50.dat" "$T/s50_want.dat"
expect 1 "is the capture being replayed" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/s.dat"
check "the replayed file is untouched" same "$T/srec.dat" "$T/s.dat"
expect 2 "cannot write" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/no/dir/r.dat"
expect 1 "is the same file as --record" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/a.dat" --preview "$T/a.dat"
expect 1 "is the capture being replayed" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --preview "$T/s.dat"
check "aliasing refused: nothing written" test ! -e "$T/a.dat"
# a preview that cannot be written: status 2, said at once, the recording kept whole
expect 2 "p.png: cannot write" -- "$TOOL" camera --replay "$T/s.dat" -W 400 -H 160 --row-tags 0 --record "$T/keep.dat" --preview "$T/no/dir/p.png"
check "failed preview: the recording is kept, the file" same "$T/keep.dat" "$T/s.dat"

# Ctrl-C: a FIFO that gives 30 frames, then stays open; SIGINT ends the
# recording with a valid file of those 30 frames, and the tool dies of SIGINT
mkfifo "$T/fifo"
"$TOOL" camera --replay "$T/fifo" -W 400 -H 160 --row-tags 0 --record "$T/int.dat" --preview "$T/int.png" >"$T/int_out" 2>"$T/int_err" &
PID=$!
exec 3>"$T/fifo"
head -c $((30 * 8000)) "$T/s.dat" >&3
n=0 # the progress line (once a second) counts the frames read, written and flushed
while ! grep -q "camera: 30 frames" "$T/int_err" && [ $n -lt 300 ]; do sleep 0.1; n=$((n+1)); done
kill -INT "$PID"
wait "$PID"; status=$?; PID=
exec 3>&-
check "Ctrl-C: the tool dies of SIGINT (status $status, want 130)" test "$status" -eq 130
head -c $((30 * 8000)) "$T/s.dat" >"$T/s30.dat"
check "Ctrl-C: the recording holds the 30 frames received" same "$T/int.dat" "$T/s30.dat"
check "Ctrl-C: no temporary left" test -z "$(find "$T" -name '.spikerecon-*.tmp')"
check "Ctrl-C: said so" grep -q "interrupted after 30 frames; $T/int.dat holds every frame received" "$T/int_err"
# --seconds: a FIFO that stays open ends the recording by itself, with a
# valid file of the frames that came (the first ones of what was sent)
exec 3<>"$T/fifo"  # read-write: the FIFO never sees its writer leave
head -c $((40 * 8000)) "$T/s.dat" >&3 &
PID=$!
expect 0 "recorded" -- timeout 60 "$TOOL" camera --replay "$T/fifo" -W 400 -H 160 --row-tags 0 --record "$T/sec.dat" --seconds 0.5
kill "$PID" 2>/dev/null; PID=
exec 3>&-
n=$(($(size "$T/sec.dat") / 8000))
head -c $((n * 8000)) "$T/s.dat" >"$T/sec_want.dat"
check "--seconds: whole frames ($n), the first ones sent" test "$n" -ge 1 -a "$(size "$T/sec.dat")" -eq $((n * 8000))
check "--seconds: the frames are those sent" same "$T/sec.dat" "$T/sec_want.dat"
check "no temporary files left" test -z "$(find "$T" -name '.spikerecon-*.tmp')"

echo "cli_camera_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
