#!/bin/sh
# cli_formats_test.sh TOOL - the frame outputs of `reconstruct`, chosen by the
# extension of -o, each decoded by tests/cli_format_check.c (stb_image for
# PNG, its own reader for PGM, PFM and Y4M): PNG 8 and 16 bit, PGM 8 and 16
# bit and Y4M hold the same gray levels as each other and as the 16-bit levels
# computed from the PFM's floats (which are in spikes per poll: TFP over 41
# polls gives multiples of 1/41, and the PFM rows are stored bottom first);
# headers and sizes are checked; a range and one frame take the same
# formats; --number seq with --step numbers 0, 1, 2, ...; -o - writes Y4M to
# a pipe; an unknown extension and --depth 16 with PFM or Y4M are refused.
TOOL=${1:-build/spikerecon}
CC=${CC:-cc}
STB_DIR=${STB_DIR:-/usr/include/stb}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
check() { d=$1; shift; if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $d"; fi; }
expect() { # expect STATUS MESSAGE-SUBSTRING -- command...
    want=$1; msg=$2; shift 3
    "$@" >"$T/out" 2>"$T/err"; got=$?
    if [ "$got" -eq "$want" ] && { [ -z "$msg" ] || grep -qF -- "$msg" "$T/err"; }; then pass=$((pass+1))
    else fail=$((fail+1)); echo "FAIL: $* -> status $got (want $want), output:"; cat "$T/err"; fi
}
$CC -std=c99 -O1 -isystem "$STB_DIR" tests/cli_format_check.c -o "$T/fc" -lm || { echo "FAIL: cannot build tests/cli_format_check.c"; exit 1; }
pixels() { "$T/fc" "$@" | tail -n +2; } # the values without the header line
same_pixels() { pixels $1 >"$T/a.txt" && pixels $2 >"$T/b.txt" && cmp -s "$T/a.txt" "$T/b.txt"; }

"$TOOL" demo -o "$T/demo.png" >/dev/null 2>&1
"$TOOL" simulate "$T/demo.png" -W 64 -H 48 --frames 80 --vx 0.3 --seed 5 -o "$T/s.dat" >/dev/null 2>&1
R="$T/s.dat -W 64 -H 48 --method tfp --window 41 --rate 0.6"
for o in a.png a.pgm a.pfm a.y4m; do expect 0 "" -- "$TOOL" reconstruct $R --at 40 -o "$T/$o"; done
expect 0 "" -- "$TOOL" reconstruct $R --at 40 --depth 16 -o "$T/a16.png"
expect 0 "" -- "$TOOL" reconstruct $R --at 40 --depth 16 -o "$T/a16.pgm"

check "PNG 16: 16 bits per sample, 64x48" test "$("$T/fc" "$T/a16.png" | head -1)" = "PNG 64 48 16"
check "PGM 16: P5, maxval 65535, header + 2 bytes a pixel" test "$("$T/fc" "$T/a16.pgm" | head -1)" = "PGM 64 48 16"
check "PGM 8: P5, maxval 255, header + 1 byte a pixel" test "$("$T/fc" "$T/a.pgm" | head -1)" = "PGM 64 48 8"
check "PFM header: Pf, 64 48, scale -1 (little-endian)" test "$(head -3 "$T/a.pfm" | tr '\n' ' ')" = 'Pf 64 48 -1.0 '
check "PNG 16 (stb_image, 16 bit) = PGM 16" same_pixels "$T/a16.png" "$T/a16.pgm"
check "PFM floats as 16-bit levels (white 0.6) = PGM 16: values and row order" same_pixels "$T/a.pfm 0.6" "$T/a16.pgm"
check "PNG 8 = PGM 8" same_pixels "$T/a.png" "$T/a.pgm"
check "Y4M frame 0 = PGM 8" same_pixels "$T/a.y4m 0" "$T/a.pgm"
pixels "$T/a.pfm" | awk '{ c = $1 * 41; if (c < -1e-4 || c > 41.0001 || (c - int(c + 0.5)) ^ 2 > 1e-8) bad++ } END { exit bad > 0 }'
check "PFM values are spikes per poll (TFP over 41 polls: multiples of 1/41 in [0, 1])" test $? -eq 0
pixels "$T/a16.pgm" | awk '$1 != int($1 / 257) * 257 { odd++ } END { exit odd == 0 }'
check "PGM 16 holds more than 8 bits of gray (not 8-bit levels times 257)" test $? -eq 0

# a range: the same formats; Y4M frames counted; -o - to a pipe
expect 0 "" -- "$TOOL" reconstruct $R --from 20 --to 60 --step 10 -o "$T/r.y4m"
check "Y4M range: 5 frames" test "$("$T/fc" "$T/r.y4m" frames)" = 5
check "Y4M header: W64 H48, --fps default 25, mono" test "$(head -1 "$T/r.y4m")" = "YUV4MPEG2 W64 H48 F25:1 Ip A1:1 Cmono"
check "Y4M range: frame 2 (poll 40) = the single frame" same_pixels "$T/r.y4m 2" "$T/a.pgm"
"$TOOL" reconstruct $R --from 20 --to 60 --step 10 --fps 50 -o - 2>/dev/null | cat >"$T/pipe.y4m"
check "-o - to a pipe: the same video (--fps 50 in the header)" test "$(head -1 "$T/pipe.y4m")" = "YUV4MPEG2 W64 H48 F50:1 Ip A1:1 Cmono" \
    -a "$(tail -c +$(($(head -1 "$T/r.y4m" | wc -c) + 1)) "$T/r.y4m" | cksum)" = "$(tail -c +$(($(head -1 "$T/pipe.y4m" | wc -c) + 1)) "$T/pipe.y4m" | cksum)"
for ext in png pgm pfm; do
    expect 0 "" -- "$TOOL" reconstruct $R --from 20 --to 60 --step 10 -o "$T/p_%03d.$ext"
    check "range .$ext numbered by poll: p_040.$ext = the single frame" cmp -s "$T/p_040.$ext" "$T/a.$ext"
done
expect 0 "" -- "$TOOL" reconstruct $R --from 20 --to 60 --step 10 --number seq --depth 16 -o "$T/q_%d.png"
check "--number seq --step 10: q_0 .. q_4, nothing else" test "$(cd "$T" && ls q_* | tr '\n' ' ')" = "q_0.png q_1.png q_2.png q_3.png q_4.png "
check "--number seq: q_2 is poll 40 (16 bit)" cmp -s "$T/q_2.png" "$T/a16.png"
expect 0 "" -- "$TOOL" reconstruct $R --at 40 --number seq -o "$T/one_%d.pgm"
check "--number seq, one frame: numbered 0" cmp -s "$T/one_0.pgm" "$T/a.pgm"

# refused before any work
expect 1 "the extension gives the format" -- "$TOOL" reconstruct $R --at 40 -o "$T/x.jpg"
expect 1 "--depth 16: PNG and PGM only" -- "$TOOL" reconstruct $R --at 40 --depth 16 -o "$T/x.pfm"
expect 1 "--depth 16: PNG and PGM only" -- "$TOOL" reconstruct $R --from 1 --to 3 --depth 16 -o "$T/x.y4m"
expect 1 "is not 8 or 16" -- "$TOOL" reconstruct $R --at 40 --depth 12 -o "$T/x.png"
expect 1 "is not poll or seq" -- "$TOOL" reconstruct $R --at 40 --number frame -o "$T/x.png"
check "nothing written by the refusals" test -z "$(cd "$T" && ls x.* 2>/dev/null)"
check "no temporary files left" test -z "$(find "$T" -name '.spikerecon-*.tmp')"

echo "cli formats: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
