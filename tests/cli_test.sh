#!/bin/sh
# cli_test.sh TOOL - the command-line tool: exit statuses (0 ok, 1 usage,
# 2 bad data), one-line messages naming the file, and no half-written output.
TOOL=${1:-build/spikerecon}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0

# expect STATUS MESSAGE-SUBSTRING -- command...
expect() {
    want=$1; msg=$2; shift 3
    "$@" >"$T/out" 2>"$T/err"; got=$?
    if [ "$got" -eq "$want" ] && grep -q -- "$msg" "$T/err" "$T/out"; then pass=$((pass+1))
    else fail=$((fail+1)); echo "FAIL: $* -> status $got (want $want), output:"; cat "$T/err" "$T/out"; fi
}
check() { # check DESCRIPTION test-expression...
    d=$1; shift
    if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $d"; fi
}

# a scene to simulate from: the demo writes one (its left column is the ground truth)
expect 0 "wrote" -- "$TOOL" demo -o "$T/demo.png"
check "demo png exists" test -s "$T/demo.png"
expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 60 --vx 0.5 --seed 3 -o "$T/s.dat" --gt-at 10,30 --gt-prefix "$T/gt_"
check "simulate: 60 frames of 400x160" test "$(wc -c <"$T/s.dat")" -eq $((60 * 400 * 160 / 8))
check "simulate: ground truth written" test -s "$T/gt_30.png"
check "simulate: no temporary files" test -z "$(ls "$T" | grep '\.tmp$')"
expect 0 "60 frames" -- "$TOOL" info "$T/s.dat" -W 400 -H 160
expect 0 "hot pixels" -- "$TOOL" info "$T/s.dat" -W 400 -H 160
expect 0 "" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --window 21 --rate 0.6 --at 30 -o "$T/r.png" --gt "$T/gt_30.png"
check "reconstruct: png written" test -s "$T/r.png"
expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfi --rate 0.6 --at 30 -o "$T/r.png" --gt "$T/gt_30.png"
expect 0 "5 / 5 frames" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method tfp --from 10 --to 50 --step 10 -o "$T/f_%03d.png"
check "range: five files" test "$(ls "$T" | grep -c '^f_0[1-5]0\.png$')" -eq 5
expect 0 "automatic exposure" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/auto.png"
# MAHTF is the default method; its ablations and presets, one frame and a range
expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --rate 0.6 --at 30 -o "$T/m.png" --gt "$T/gt_30.png"
for m in stf ltf; do
    expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --method $m --rate 0.6 --at 30 -o "$T/m.png" --gt "$T/gt_30.png"
done
for p in fast balanced quality; do
    expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --preset $p --rate 0.6 --at 30 -o "$T/m.png" --gt "$T/gt_30.png"
done
expect 0 "PSNR" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --stf-radius 4 --ltf-interval 6 --ltf-radius 2 --local-window 15 \
    --block 6 --ridge 2 --interp bicubic --prelim spikes --no-shortcuts --rate 0.6 --at 30 -o "$T/m.png" --gt "$T/gt_30.png"
expect 0 "3 / 3 frames (mahtf)" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 20 --to 22 -o "$T/mr_%02d.png"
check "mahtf range: three files" test "$(ls "$T" | grep -c '^mr_2[0-2]\.png$')" -eq 3

# the dependency-free example program
MINIMAL=$(dirname "$TOOL")/minimal
if [ -x "$MINIMAL" ]; then
    expect 0 "wrote" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 250 --frames 50 -o "$T/pku.dat"
    expect 0 "poll 25 written" -- "$MINIMAL" "$T/pku.dat" 25 "$T/m.pgm"
    check "minimal: a 400x250 PGM" test "$(wc -c <"$T/m.pgm")" -eq $((100000 + 15))
    expect 2 "out of range" -- "$MINIMAL" "$T/pku.dat" 50 "$T/m2.pgm"
fi

# bad usage: exit 1
expect 1 "usage" -- "$TOOL"
expect 1 "unknown command" -- "$TOOL" frobnicate
expect 1 "usage" -- "$TOOL" info
expect 1 "unknown option" -- "$TOOL" info "$T/s.dat" --bogus
expect 1 "is not a whole number" -- "$TOOL" info "$T/s.dat" -W abc
expect 1 "is not one of" -- "$TOOL" info "$T/s.dat" --flip sideways
expect 1 "multiple of 8" -- "$TOOL" info "$T/s.dat" -W 5 -H 5
expect 1 "is not one of" -- "$TOOL" reconstruct "$T/s.dat" --method magic --at 1 -o "$T/x.png"
expect 1 "not a valid choice" -- "$TOOL" reconstruct "$T/s.dat" --preset turbo --at 1 -o "$T/x.png"
expect 1 "is not a whole number" -- "$TOOL" reconstruct "$T/s.dat" --ltf-radius 99 --at 1 -o "$T/x.png"
expect 1 "pattern" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 1 --to 5 -o "$T/x.png"
expect 1 "usage" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 -o "$T/x.png"
expect 1 "after --to" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --from 9 --to 5 -o "$T/x_%d.png"
expect 1 "needs a value" -- "$TOOL" simulate "$T/demo.png" -o
expect 1 "not below --frames" -- "$TOOL" simulate "$T/demo.png" -o "$T/y.dat" --frames 10 --gt-at 10
expect 1 "multiple of 8" -- "$TOOL" simulate "$T/demo.png" -W 5 -H 5 -o "$T/y.dat"
expect 1 "is not a number" -- "$TOOL" simulate "$T/demo.png" -o "$T/y.dat" --rate 2
check "no output after usage errors" test ! -e "$T/x.png" -a ! -e "$T/y.dat"

# bad data: exit 2, naming the file
expect 2 "nothing.dat: cannot read" -- "$TOOL" info "$T/nothing.dat"
head -c 30000 "$T/s.dat" > "$T/cut.dat"
expect 2 "cut.dat: size is not a whole number of 8000-byte frames" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160
expect 2 "6000 bytes left over" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160
expect 0 "3 frames" -- "$TOOL" info "$T/cut.dat" -W 400 -H 160 --keep-whole-frames
head -c 100 "$T/s.dat" > "$T/tiny.dat"
expect 2 "less than one 8000-byte frame" -- "$TOOL" info "$T/tiny.dat" -W 400 -H 160
: > "$T/empty.dat"
expect 2 "no frames" -- "$TOOL" info "$T/empty.dat"
expect 2 "beyond the last poll" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 60 -o "$T/z.png"
expect 2 "cannot read image" -- "$TOOL" simulate "$T/s.dat" -o "$T/y.dat"
expect 2 "cannot write" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/no/such/dir/z.png"
expect 2 "cannot write" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 5 -o "$T/no/such/dir/y.dat"
expect 2 "cannot write ground truth" -- "$TOOL" simulate "$T/demo.png" -W 400 -H 160 --frames 5 -o "$T/y.dat" --gt-at 1 --gt-prefix "$T/no/dir/g"
expect 2 "ground truth is" -- "$TOOL" reconstruct "$T/s.dat" -W 400 -H 160 --at 5 -o "$T/z.png" --gt "$T/demo.png"
check "no output after data errors" test ! -e "$T/z.png" -a ! -e "$T/y.dat"
check "no temporary files left" test -z "$(find "$T" -name '*.tmp')"

for extra in tests/cli_*_test.sh; do # the parts' own CLI tests
    case "$extra" in tests/cli_data_test.sh|tests/cli_test.sh) continue;; esac
    [ -f "$extra" ] || continue
    if sh "$extra" "$TOOL"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $extra"; fi
done
echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
