#!/bin/sh
# cli_bad_input_test.sh TOOL - every row of docs/bad-inputs.md, run: each bad
# input must give its exit status (1 bad usage, 2 bad data) and a one-line
# message containing the documented text, and leave no output file (nor a
# temporary) behind. The table and this script must list the same rows: a row
# in one and not the other fails the test. Rows that need root (a block
# device node) fail when SPKR_TEST_AS_ROOT=1 and cannot run (CI sets it).
TOOL=${1:-build/spikerecon}
case "$TOOL" in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac # absolute: some rows run in the scratch directory
DOC=$(dirname "$0")/../docs/bad-inputs.md
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0; ids=""
# temporaries of the tool left anywhere in the scratch directory
temps() { find "$T" -name '.spikerecon-*.tmp' 2>/dev/null; }

# row ID STATUS MESSAGE -- command...   (MESSAGE: a fixed substring of stderr)
row() {
    id=$1; want=$2; msg=$3; shift 4
    ids="$ids $id"
    "$@" >"$T/out" 2>"$T/err"; got=$?
    if [ -n "${BAD_INPUT_DRAFT:-}" ]; then # print a table row instead of checking
        printf '| %s | %s | %s | `%s` | %s |\n' "$id" "$(echo "$*" | sed "s|$T/||g; s|^$TOOL|spikerecon|")" "$want" "$msg" \
            "$(grep -m1 '^spikerecon' "$T/err" | sed "s|$T/||g")"; return; fi
    doc=$(grep -F "| $id |" "$DOC")
    if [ "$got" -ne "$want" ] || ! grep -qF -- "$msg" "$T/err"; then
        fail=$((fail+1)); echo "FAIL $id: $* -> status $got (want $want, message '$msg'):"; cat "$T/err"
    elif ! grep -q '^spikerecon' "$T/err"; then
        fail=$((fail+1)); echo "FAIL $id: no line starting 'spikerecon'"
    elif [ "$(grep -c '^spikerecon: ' "$T/err")" -gt 1 ]; then
        fail=$((fail+1)); echo "FAIL $id: more than one message:"; cat "$T/err"
    elif [ -n "$(temps)" ]; then
        fail=$((fail+1)); echo "FAIL $id: a temporary left behind: $(temps)"; rm -f $(temps)
    elif [ -z "$doc" ] || ! printf '%s\n' "$doc" | grep -qF "| $want |" || ! printf '%s\n' "$doc" | grep -qF -- "\`$msg\`"; then
        fail=$((fail+1)); echo "FAIL $id: docs/bad-inputs.md has no row '| $id |' with status $want and message \`$msg\`"
    else pass=$((pass+1)); fi
}
# absent ID FILE...: the files (and their .tmp) must not exist
absent() {
    id=$1; shift
    for f in "$@"; do
        if [ -e "$f" ] || [ -e "$f.tmp" ]; then fail=$((fail+1)); echo "FAIL $id: $f left behind"; else pass=$((pass+1)); fi
    done
}

# inputs: a 16x16 gradient image (binary PGM), 50 polls of it, broken variants
{ printf 'P5\n16 16\n255\n'; i=0; while [ $i -lt 256 ]; do printf "\\$(printf '%03o' $i)"; i=$((i+1)); done; } > "$T/img.pgm"
{ printf 'P5\n16 16\n255\n'; i=0; while [ $i -lt 256 ]; do printf "\\$(printf '%03o' $((i * 7 % 256)))"; i=$((i+1)); done; } > "$T/img2.pgm"
{ printf 'P5\n3 3\n255\n'; printf '\000\100\200\300\377\000\100\200\300'; } > "$T/odd.pgm"
"$TOOL" simulate "$T/img.pgm" -o "$T/s.dat" --frames 50 --seed 1 2>/dev/null || { echo "FAIL: cannot simulate the test input"; exit 1; }
S="$T/s.dat"
: > "$T/empty.dat"
head -c 20 "$S" > "$T/short.dat"
head -c 100 "$S" > "$T/cut.dat"
mkdir "$T/dir.dat" "$T/dir.png" "$T/r0"
echo "not an image" > "$T/bad.png"
: > "$T/empty.png"
head -c 16777217 /dev/zero > "$T/huge.dat"
cp "$S" "$T/s.orig"; cp "$T/img.pgm" "$T/img.orig"

# --- bad usage (status 1) ---------------------------------------------------
row U01 1 "usage:" -- "$TOOL"
row U02 1 "unknown command 'frobnicate'" -- "$TOOL" frobnicate
row U03 1 "usage: spikerecon info FILE" -- "$TOOL" info
row U04 1 "info: unknown option '--bogus'" -- "$TOOL" info "$S" --bogus
row U05 1 "-W needs a value" -- "$TOOL" info "$S" -W
row U06 1 "-W: 'abc' is not a whole number in [1, 16384]" -- "$TOOL" info "$S" -W abc
row U07 1 "-W: '0' is not a whole number in [1, 16384]" -- "$TOOL" info "$S" -W 0
row U08 1 "-H: '16385' is not a whole number in [1, 16384]" -- "$TOOL" info "$S" -H 16385
row U09 1 "is not a whole number in [1, 16384]" -- "$TOOL" info "$S" -W 99999999999999999999
row U10 2 "not a whole number of 7-byte frames (7x7)" -- "$TOOL" info "$S" -W 7 -H 7
row U11 1 "frame size 16384x16384: too big" -- "$TOOL" info "$S" -W 16384 -H 16384
row U12 1 "--flip: 'up' is not one of vertical, none, rot180" -- "$TOOL" info "$S" --flip up
row U13 1 "--row-tags is 4" -- "$TOOL" info "$S" -W 16 -H 16 --row-tags 4
row U14 1 "12x2 is not a valid frame size" -- "$TOOL" info "$S" -W 12 -H 2 --row-tags 8
row U15 1 "--row-tags: '5000' is not a whole number in [0, 4096]" -- "$TOOL" info "$S" --row-tags 5000
row U16 1 "info: one FILE only" -- "$TOOL" info "$S" "$S"
row U17 1 "usage: spikerecon simulate IMAGE -o OUT.dat" -- "$TOOL" simulate "$T/img.pgm"
row U18 1 "--frames: '0' is not a whole number" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --frames 0
row U19 1 "--rate: 'nan' is not a number in [1e-06, 1]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --rate nan
row U20 1 "--rate: '2' is not a number in [1e-06, 1]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --rate 2
row U21 1 "--vx: '1e5' is not a number in [-10000, 10000]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --vx 1e5
row U22 1 "--seed: '-1' is not a whole number in [0, 18446744073709551615]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --seed -1
row U23 1 "--threshold-spread: '0.6' is not a number in [0, 0.5]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --threshold-spread 0.6
row U24 1 "--gt-at: '10,abc' is not a list" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --gt-at 10,abc
row U25 1 "--gt-at: poll 10 is not below --frames 10" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --frames 10 --gt-at 10
row U28 1 "simulate: unknown option '--bogus'" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --bogus 1
absent U17-28 "$T/u.dat"
row U29 1 "usage: spikerecon reconstruct FILE" -- "$TOOL" reconstruct "$S" -W 16 -H 16 -o "$T/u.png"
row U30 1 "usage: spikerecon reconstruct FILE" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 --from 1 --to 2 -o "$T/u.png"
row U31 1 "--method: 'magic' is not one of" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --method magic --at 1 -o "$T/u.png"
row U32 1 "--window: '0' is not a whole number in [1, 65535]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --window 0 --at 1 -o "$T/u.png"
row U33 1 "--tfi-m: '0' is not a whole number in [1, 64]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --method tfi --tfi-m 0 --at 1 -o "$T/u.png"
row U34 1 "--search: '0' is not a whole number in [1, 32767]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --method tfi --search 0 --at 1 -o "$T/u.png"
row U35 1 "--rate: '0' is not a number in [1e-06, 1]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --rate 0 --at 1 -o "$T/u.png"
row U36 1 "--at: '-1' is not a whole number" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at -1 -o "$T/u.png"
row U37 1 "--step: '0' is not a whole number" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 --step 0 -o "$T/u%d.png"
row U38 1 "--from 9 is after --to 5" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 9 --to 5 -o "$T/u%d.png"
row U39 1 "a range needs a pattern with one %d" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/u.png"
row U40 1 "a range needs a pattern with one %d" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/u%s.png"
row U41 1 "a range needs a pattern with one %d" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/u%d%d.png"
row U42 1 "--gt compares one frame: use it with --at" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/u%d.png" --gt "$T/img.pgm"
row U43 1 "demo: unknown option '--bogus'" -- "$TOOL" demo --bogus
row U97 1 "demo: unexpected argument 'extra'" -- "$TOOL" demo extra
row U98 1 "usage: spikerecon reconstruct" -- "$TOOL" reconstruct -j 2 -o "$T/u.png"
row U99 1 "usage: spikerecon reconstruct" -- "$TOOL" reconstruct "$S" "$S"
row U100 1 "--debug-map shows one frame of one input" -- "$TOOL" reconstruct "$S" "$S" -W 16 -H 16 --at 5 -o "$T/u_%n.png" --debug-map "$T/m.png"
row U101 1 "--debug-map shows one MAHTF frame: use it with --at" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/u%d.png" --debug-map "$T/m.png"
row U50 1 "--preset: 'turbo' is not one of fast, balanced, quality" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --preset turbo
row U51 1 "--interp: 'nearest' is not bilinear or bicubic" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --interp nearest
row U52 1 "--prelim: 'raw' is not tfi or spikes" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --prelim raw
row U53 1 "--ridge: '0' is not a number in [1e-06, 1e+06]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --ridge 0
row U54 1 "--ltf-radius: '9' is not a whole number in [1, 8]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --ltf-radius 9
row U55 1 "--local-window: '2' is not a whole number in [3, 255]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --local-window 2
row U56 1 "--gt prints to stdout: it cannot be used with -o -" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o - --gt "$T/img.pgm"
row U57 1 "--workers: '65' is not a whole number in [0, 64]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --workers 65
row U58 1 "--fps: '0' is not a whole number in [1, 1000000]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.y4m" --fps 0
row U59 1 "s.dat is the spike file being read; not replaced" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$S"
row U60 1 "img.pgm is the ground truth; not replaced" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/img.pgm" --gt "$T/img.pgm"
row U61 1 "img.pgm is the input image; not replaced" -- "$TOOL" simulate "$T/img.pgm" -o "$T/img.pgm"
row U62 1 "--search: '32768' is not a whole number in [1, 32767]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --search 32768
cmp -s "$S" "$T/s.orig" && cmp -s "$T/img.pgm" "$T/img.orig" && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL U59-61: an input was replaced"; }
absent U29-62 "$T/u.png" "$T/u1.png" "$T/u%s.png" "$T/u.y4m"

# --- bad data (status 2) ----------------------------------------------------
row D01 2 "nothing.dat: cannot read: No such file or directory" -- "$TOOL" info "$T/nothing.dat" -W 16 -H 16
row D02 2 "dir.dat: cannot read: Is a directory" -- "$TOOL" info "$T/dir.dat" -W 16 -H 16
row D03 2 "empty.dat: no frames" -- "$TOOL" info "$T/empty.dat" -W 16 -H 16
row D04 2 "short.dat: 20 bytes is less than one 32-byte frame" -- "$TOOL" info "$T/short.dat" -W 16 -H 16
row D05 2 "cut.dat: size is not a whole number of 32-byte frames (16x16): 3 whole frames and 4 bytes left over" -- "$TOOL" info "$T/cut.dat" -W 16 -H 16
row D06 2 "short.dat: no frames" -- "$TOOL" info "$T/short.dat" -W 16 -H 16 --keep-whole-frames
row D07 2 "s.dat: 1600 bytes is less than one 12500-byte frame of 400x250 (wrong -W/-H?)" -- "$TOOL" info "$S"
row D09 2 "poll 50 is beyond the last poll 49" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 50 -o "$T/d.png"
row D10 2 "poll 60 is beyond the last poll 49" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 40 --to 60 -o "$T/d%d.png"
row D11 2 "cut.dat: size is not a whole number" -- "$TOOL" reconstruct "$T/cut.dat" -W 16 -H 16 --at 1 -o "$T/d.png"
row D12 2 "nodir/d.png: cannot write" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/nodir/d.png"
row D13 2 "dir.png: cannot write" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/dir.png"
row D14 2 "nope.png: cannot read image" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/d.png" --gt "$T/nope.png"
row D15 2 "odd.pgm: ground truth is 3x3, the stream 16x16" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/d.png" --gt "$T/odd.pgm"
row D16 2 "r1/x.png: cannot write" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 0 --to 1 -o "$T/r%d/x.png"
row D31 2 "stdin: no frames" -- "$TOOL" info - -W 16 -H 16 <"$T/empty.dat"
row D32 2 "stdin: 20 bytes is less than one 32-byte frame" -- "$TOOL" info - -W 16 -H 16 <"$T/short.dat"
row D33 2 "stdin: size is not a whole number of 32-byte frames (16x16): 3 whole frames and 4 bytes left over" -- "$TOOL" info - -W 16 -H 16 <"$T/cut.dat"
row D34 2 "stdin: size is not a whole number of 32-byte frames" -- "$TOOL" reconstruct - -W 16 -H 16 --at 1 -o "$T/d.png" <"$T/cut.dat"
row D35 2 "stdin: poll 60 is beyond the last poll 49" -- "$TOOL" reconstruct - -W 16 -H 16 --method tfp --from 40 --to 60 -o "$T/d%d.png" <"$S"
row D36 2 "stdin: poll 60 is beyond the last poll 49" -- "$TOOL" reconstruct - -W 16 -H 16 --method tfp --from 40 --to 60 -o "$T/d.y4m" <"$S"
row D37 2 "nodir/d.y4m: cannot write" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/nodir/d.y4m"
if [ -c /dev/full ]; then
    row D39 2 "stdout: cannot write: No space left on device" -- sh -c "'$TOOL' reconstruct '$S' -W 16 -H 16 --method tfp --from 1 --to 3 -o - >/dev/full"
else ids="$ids D39"; echo "cli bad inputs: no /dev/full here, D39 not run"; fi
# formerly D08: more than 2^24 frames is read when --max-frames allows it (D63: not by default)
"$TOOL" info "$T/huge.dat" -W 8 -H 1 --max-frames 16777217 >"$T/out" 2>"$T/err" && grep -qF "16777217 frames" "$T/out" && pass=$((pass+1)) ||
    { fail=$((fail+1)); echo "FAIL: info of huge.dat (2^24 + 1 frames) with --max-frames 16777217 did not give 16777217 frames"; cat "$T/err"; }
absent D09-39 "$T/d.png" "$T/d40.png" "$T/d49.png" "$T/d.y4m" "$T/nodir" "$T/r0/x.png"
row D17 2 "nope.png: cannot read image: No such file or directory" -- "$TOOL" simulate "$T/nope.png" -o "$T/d.dat"
row D18 2 "bad.png: cannot read image" -- "$TOOL" simulate "$T/bad.png" -o "$T/d.dat"
row D19 2 "empty.png: cannot read image" -- "$TOOL" simulate "$T/empty.png" -o "$T/d.dat"
row D20 2 "dir.dat: cannot read image" -- "$TOOL" simulate "$T/dir.dat" -o "$T/d.dat"
row D21 2 "nodir/d.dat: cannot write" -- "$TOOL" simulate "$T/img.pgm" -o "$T/nodir/d.dat" --frames 10 --gt-at 5 --gt-prefix "$T/gt"
row D22 2 "dir.dat: cannot write" -- "$TOOL" simulate "$T/img.pgm" -o "$T/dir.dat" --frames 10
row D23 2 "nodir/gt5.png: cannot write: No such file or directory" -- "$TOOL" simulate "$T/img.pgm" -o "$T/d.dat" --frames 10 --gt-at 5 --gt-prefix "$T/nodir/gt"
row D24 2 "nodir/demo.png: cannot write" -- "$TOOL" demo -o "$T/nodir/demo.png"
absent D17-24 "$T/d.dat" "$T/gt5.png"
# --- flow ---------------------------------------------------------------------
F1="$T/img.pgm"; F2="$T/img2.pgm"
row U44 1 "usage: spikerecon flow A.png B.png -o FLOW.flo" -- "$TOOL" flow
row U45 1 "usage: spikerecon flow A.png B.png -o FLOW.flo" -- "$TOOL" flow "$F1" "$F2"
row U46 1 "-o needs a value" -- "$TOOL" flow "$F1" "$F2" -o
row U47 1 "--vis needs a value" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --vis
row U48 1 "flow: unknown option '--bogus'" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --bogus
row U49 1 "flow: more than two input images" -- "$TOOL" flow "$F1" "$F2" "$F1" -o "$T/v.flo"
row D25 2 "nope.png: cannot read image" -- "$TOOL" flow "$F1" "$T/nope.png" -o "$T/v.flo"
row D26 2 "bad.png: cannot read image" -- "$TOOL" flow "$T/bad.png" "$F2" -o "$T/v.flo"
row D27 2 "img.pgm is 16x16 but" -- "$TOOL" flow "$F1" "$T/odd.pgm" -o "$T/v.flo"
row D28 2 "nodir/v.flo: cannot write" -- "$TOOL" flow "$F1" "$F2" -o "$T/nodir/v.flo"
row D29 2 "dir.dat: cannot write" -- "$TOOL" flow "$F1" "$F2" -o "$T/dir.dat"
row D30 2 "nodir/v.png: cannot write: No such file or directory" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --vis "$T/nodir/v.png"
absent U44-D30 "$T/v.flo"
[ -d "$T/dir.dat" ] && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL: dir.dat replaced"; }

# --- issue 11: hostile images, bounds, inputs and outputs, special outputs ------
bytes() { for b in "$@"; do printf "\\$(printf '%03o' "$b")"; done; } # bytes N...: bytes of these values
be32() { bytes $(($1 >> 24 & 255)) $(($1 >> 16 & 255)) $(($1 >> 8 & 255)) $(($1 & 255)); }
# png W H N: a W x H 8-bit gray PNG whose image data is one stored DEFLATE
# block of N zero bytes (4x4 needs 20: 4 rows of a filter byte and 4 pixels);
# the CRCs and the Adler-32 are 0 (not checked)
png() {
    bytes 137 80 78 71 13 10 26 10
    be32 13; printf IHDR; be32 "$1"; be32 "$2"; bytes 8 0 0 0 0; be32 0
    be32 $(($3 + 11)); printf IDAT; bytes 120 1 1 $(($3 & 255)) $(($3 >> 8)) $(((65535 - $3) & 255)) $(((65535 - $3) >> 8))
    head -c "$3" /dev/zero; be32 0; be32 0
    be32 0; printf IEND; be32 0
}
png 4 4 20 > "$T/p4.png"
png 30000 30000 20 > "$T/big.png"
png 16384 4096 20 > "$T/thin.png"
png 4 4 10 > "$T/early.png"
png 4 4 30 > "$T/more.png"
head -c $(($(wc -c < "$T/p4.png") - 12)) "$T/p4.png" > "$T/noend.png"
head -c 50 "$T/p4.png" > "$T/cutpng.png"
{ head -c 33 "$T/p4.png"; be32 0; printf IDAT; be32 0; tail -c +34 "$T/p4.png"; } > "$T/emptyidat.png"
{ cat "$T/p4.png"; head -c 17825792 /dev/zero; } > "$T/long.png"
printf '#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n\002\002\000\010' > "$T/hdr.hdr"
{ bytes 0 0 2 0 0 0 0 0 0 0 0 0 4 0 4 0 8 0; head -c 16 /dev/zero; } > "$T/tga.tga"
{ bytes 255 216 255 224; head -c 20 /dev/zero; } > "$T/jpg.jpg"
printf 'P2\n4 4\n255\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n' > "$T/p2.pgm"
{ printf 'P5\n16 16\n255\n'; head -c 100 "$T/img.pgm"; } > "$T/cut.pgm"
{ printf 'P6\n4 4\n255\n'; head -c 10 /dev/zero; } > "$T/cut.ppm"
{ printf 'P5\n4 4\n0\n'; head -c 16 /dev/zero; } > "$T/max0.pgm"
{ printf 'P5\n4 4\n100\n'; i=0; while [ $i -lt 16 ]; do printf '\310'; i=$((i+1)); done; } > "$T/over.pgm"
{ printf 'P5\n#'; head -c 5000 /dev/zero | tr '\000' x; printf '\n4 4\n255\n'; head -c 16 /dev/zero; } > "$T/longhead.pgm"
cp "$T/img.pgm" "$T/gt_0.png"; cp "$T/gt_0.png" "$T/gt_0.orig"
ln "$S" "$T/hard.png"; ln "$S" "$T/f2.png"; ln -s "$T/img.pgm" "$T/link.png"; ln -s "$T/nothing" "$T/dangling.png"
long=$(printf '%0256d' 0)
gt257=$(i=0; while [ $i -lt 257 ]; do printf '%d,' $i; i=$((i+1)); done; printf 0)

# usage: every integer option takes whole numbers only; lists and patterns are bounded
row U63 1 "--seed: '1.9' is not a whole number in [0, 18446744073709551615]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --seed 1.9
row U64 1 "--frames: '1.9' is not a whole number in [1, 2147483647]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --frames 1.9
row U65 1 "--at: '2.5' is not a whole number in [0, 2147483647]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 2.5 -o "$T/u.png"
row U82 1 "--workers: '1e1' is not a whole number in [0, 64]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 2 --workers 1e1 -o "$T/u.png"
row U83 1 "-W: ' 16' is not a whole number in [1, 16384]" -- "$TOOL" info "$S" -W " 16" -H 16
# PNG names of one frame are patterns too: checked before the input is opened (it does not exist here)
row U84 1 "u%.png' is not a valid image name" -- "$TOOL" reconstruct "$T/nothing.dat" -W 16 -H 16 --at 1 -o "$T/u%.png"
row U85 1 "-o: 'f%999999999d.png' is not a valid image name" -- sh -c "cd '$T' && '$TOOL' reconstruct nothing.dat -W 16 -H 16 --at 1 -o 'f%999999999d.png'"
# the filters' bounds are the library's (SPKR_MAHTF_MAX_*), their reach too
row U86 1 "--stf-radius: '33' is not a whole number in [1, 32]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --stf-radius 33
row U87 1 "--ltf-interval: '65' is not a whole number in [1, 64]" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --ltf-interval 65
row U88 1 "--ltf-interval x --ltf-radius + --stf-radius polls each side, at most 256" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --ltf-interval 64 --ltf-radius 8
row U89 1 "the extension gives the format: .png, .pgm, .pfm or .y4m" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.jpg"
row U90 1 "--depth 16: PNG and PGM only" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.pfm" --depth 16
row U91 1 "--depth: '12' is not 8 or 16" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --depth 12
row U92 1 "--number: 'frame' is not poll or seq" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --number frame
row U66 1 "--gt-at: 5 is listed twice" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --frames 10 --gt-at 5,5
row U67 1 "is not a list of at most 256 whole numbers in [0, 2147483647]" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --gt-at "$gt257"
row U68 1 "a range needs a pattern with one %d" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/f%999999999d.png"
row U69 1 "a range needs a pattern with one %d" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 1 --to 3 -o "$T/f%100d.png"
row U70 1 "a range writes at most 1000000 image files" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 0 --to 1000000 -o "$T/u%d.png"
row U71 1 "poll 10 is not below --max-frames 5" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 10 --max-frames 5 -o "$T/u.png"
row U72 1 "--max-frames: '0' is not a whole number in [1, 2147483647]" -- "$TOOL" info "$S" -W 16 -H 16 --max-frames 0
row U81 1 "-o: the name is longer than 4095 bytes" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/$(printf '%04100d' 0)"
# an output that is an input, or two outputs that are one file: refused before any work
row U73 1 "img.pgm is the first input image; not replaced" -- "$TOOL" flow "$T/img.pgm" "$T/img2.pgm" -o "$T/img.pgm" --vis "$T/nodir/v.png"
row U74 1 "--gt-prefix: gt_0.png is the input image; not replaced" -- sh -c "cd '$T' && '$TOOL' simulate gt_0.png --gt-at 0 -o nodir/x.dat"
row U75 1 "hard.png is the spike file being read; not replaced" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/hard.png"
row U76 1 "link.png is the ground truth; not replaced" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/link.png" --gt "$T/img.pgm"
row U77 1 "f2.png is the spike file being read; not replaced" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --from 0 --to 3 -o "$T/f%d.png"
row U78 1 "v.flo is the same file as -o" -- "$TOOL" flow "$T/img.pgm" "$T/img2.pgm" -o "$T/v.flo" --vis "$T/v.flo"
row U79 1 "r0/../v.flo is the same file as -o" -- "$TOOL" flow "$T/img.pgm" "$T/img2.pgm" -o "$T/v.flo" --vis "$T/r0/../v.flo"
row U80 1 "g5.png is the same file as -o" -- "$TOOL" simulate "$T/img.pgm" -o "$T/g5.png" --frames 10 --gt-at 5 --gt-prefix "$T/g"
cmp -s "$S" "$T/s.orig" && cmp -s "$T/img.pgm" "$T/img.orig" && cmp -s "$T/gt_0.png" "$T/gt_0.orig" && [ -L "$T/link.png" ] &&
    pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL U73-80: an input was replaced"; }
absent U63-88 "$T/u.dat" "$T/u.png" "$T/u%.png" "$T/u0.png" "$T/f0.png" "$T/f1.png" "$T/nodir" "$T/v.flo" "$T/g5.png" "$T/x.dat"

# hostile images, through each command that reads one (simulate, flow, reconstruct --gt)
row D40 2 "big.png: cannot read image: 30000x30000 is too big" -- "$TOOL" simulate "$T/big.png" -o "$T/d.dat"
row D41 2 "big.png: cannot read image: 30000x30000 is too big" -- "$TOOL" flow "$T/img.pgm" "$T/big.png" -o "$T/v.flo"
row D42 2 "big.png: cannot read image: 30000x30000 is too big" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/d.png" --gt "$T/big.png"
row D43 2 "hdr.hdr: cannot read image: Radiance HDR is not accepted" -- "$TOOL" simulate "$T/hdr.hdr" -o "$T/d.dat"
row D44 2 "hdr.hdr: cannot read image: Radiance HDR is not accepted" -- "$TOOL" flow "$T/hdr.hdr" "$T/img.pgm" -o "$T/v.flo"
row D45 2 "hdr.hdr: cannot read image: Radiance HDR is not accepted" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/d.png" --gt "$T/hdr.hdr"
row D46 2 "cut.pgm: cannot read image: truncated PGM: 100 of its 256 bytes of pixels" -- "$TOOL" simulate "$T/cut.pgm" -o "$T/d.dat"
row D47 2 "cut.ppm: cannot read image: truncated PPM: 10 of its 48 bytes of pixels" -- "$TOOL" flow "$T/cut.ppm" "$T/img.pgm" -o "$T/v.flo"
row D48 2 "cutpng.png: cannot read image: truncated PNG: it ends inside a chunk" -- "$TOOL" simulate "$T/cutpng.png" -o "$T/d.dat"
row D49 2 "noend.png: cannot read image: truncated PNG: it ends before its IEND chunk" -- "$TOOL" reconstruct "$S" -W 4 -H 4 --at 5 -o "$T/d.png" --gt "$T/noend.png"
row D50 2 "early.png: cannot read image: truncated PNG: its image data ends early" -- "$TOOL" simulate "$T/early.png" -o "$T/d.dat"
row D51 2 "more.png: cannot read image: corrupt PNG image data (more than its size, or not zlib)" -- "$TOOL" simulate "$T/more.png" -o "$T/d.dat"
row D52 2 "thin.png: cannot read image: corrupt PNG: too little image data for its size" -- "$TOOL" simulate "$T/thin.png" -o "$T/d.dat"
row D53 2 "long.png: cannot read image: the file is larger than 16777256 bytes, the most a 4x4 PNG may take" -- "$TOOL" simulate "$T/long.png" -o "$T/d.dat"
row D54 2 "/dev/stdin: cannot read image: the file is larger than 16777256 bytes" -- sh -c "{ cat '$T/p4.png'; cat /dev/zero; } | '$TOOL' simulate /dev/stdin -o '$T/d.dat'"
row D55 2 "/dev/zero: cannot read image: not a PNG, binary PGM (P5) or binary PPM (P6) file" -- "$TOOL" simulate /dev/zero -o "$T/d.dat"
row D56 2 "tga.tga: cannot read image: not a PNG, binary PGM (P5) or binary PPM (P6) file" -- "$TOOL" simulate "$T/tga.tga" -o "$T/d.dat"
row D57 2 "jpg.jpg: cannot read image: JPEG is not accepted" -- "$TOOL" simulate "$T/jpg.jpg" -o "$T/d.dat"
row D58 2 "p2.pgm: cannot read image: ASCII PGM is not accepted" -- "$TOOL" simulate "$T/p2.pgm" -o "$T/d.dat"
row D59 2 "max0.pgm: cannot read image: corrupt PGM header: maxval must be 1..65535" -- "$TOOL" simulate "$T/max0.pgm" -o "$T/d.dat"
row D60 2 "over.pgm: cannot read image: corrupt PGM: a sample above its maxval 100" -- "$TOOL" simulate "$T/over.pgm" -o "$T/d.dat"
row D61 2 "longhead.pgm: cannot read image: corrupt PGM: a header longer than 4096 bytes" -- "$TOOL" simulate "$T/longhead.pgm" -o "$T/d.dat"
row D73 2 "emptyidat.png: cannot read image: corrupt PNG: an empty IDAT chunk" -- "$TOOL" simulate "$T/emptyidat.png" -o "$T/d.dat"
# streams longer than --max-frames: stopped (an endless one too), or refused by their size
row D62 2 "/dev/zero: more than 1000 frames (--max-frames 1000)" -- "$TOOL" info /dev/zero -W 8 -H 1 --max-frames 1000
row D63 2 "huge.dat: more than 16777216 frames (--max-frames 16777216)" -- "$TOOL" info "$T/huge.dat" -W 8 -H 1
row D64 2 "stdin: more than 10 frames (--max-frames 10)" -- "$TOOL" info - -W 16 -H 16 --max-frames 10 <"$S"
row D65 2 "stdin: more than 10 frames (--max-frames 10)" -- "$TOOL" reconstruct - -W 16 -H 16 --method tfp --at 5 --max-frames 10 -o "$T/d.png" <"$S"
# outputs that are not written
row D66 2 "dangling.png: cannot write: a symbolic link to a missing file; not followed" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/dangling.png"
if mknod "$T/blk" b 7 250 2>/dev/null; then
    row D67 2 "blk: cannot write: a block device; not written" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/blk"
    [ -b "$T/blk" ] && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL D67: the block device node was replaced"; }
elif [ -n "${SPKR_TEST_AS_ROOT:-}" ]; then ids="$ids D67"; fail=$((fail+1)); echo "FAIL D67: mknod failed (SPKR_TEST_AS_ROOT is set)"
else ids="$ids D67"; echo "cli bad inputs: D67 NOT RUN: mknod of a block device needs root (run as root, or set SPKR_TEST_AS_ROOT=1 to require it)"; fi
row D68 2 "s.dat/x.png: cannot write: Not a directory" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$S/x.png"
row D69 2 "cannot write: File name too long" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/$long"
row D70 2 "/dev/full: cannot write: No space left on device" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o /dev/full
row D71 2 "stdout: cannot write: No space left on device" -- sh -c "'$TOOL' info '$S' -W 16 -H 16 >/dev/full"
row D72 2 "stdout: cannot write: No space left on device" -- sh -c "'$TOOL' reconstruct '$S' -W 16 -H 16 --at 5 -o '$T/d.png' --gt '$T/img.pgm' >/dev/full"
[ -c /dev/full ] && [ -L "$T/dangling.png" ] && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL D66-72: a special output was replaced"; }
absent D40-72 "$T/d.dat" "$T/d.png" "$T/v.flo" "$T/$long"
# eval (docs/datasets.md): a data set of one file, s_key_id5.dat with its truth beside it
mkdir "$T/ds" "$T/nogt"; cp "$S" "$T/ds/s_key_id5.dat"; cp "$T/img.pgm" "$T/ds/s_key_id5.png"; cp "$S" "$T/nogt/s_key_id5.dat"
row U93 1 "usage: spikerecon eval" -- "$TOOL" eval
row U94 1 "--method: 'magic' is not one of" -- "$TOOL" eval "$T/ds" -W 16 -H 16 --methods tfp,magic
row U95 1 "--shard: '3/2' is not K/N with 0 <= K < N" -- "$TOOL" eval "$T/ds" -W 16 -H 16 --shard 3/2
row U96 1 "--csv: " -- "$TOOL" eval "$T/ds" -W 16 -H 16 --csv "$T/ds/s_key_id5.dat"
row D77 2 "does not end in _key_idK" -- "$TOOL" eval "$S" -W 16 -H 16
row D74 2 "no ground truth" -- "$TOOL" eval "$T/nogt" -W 16 -H 16
row D75 2 "img.pgm: not a CSV of" -- "$TOOL" eval --merge "$T/img.pgm"
row D76 2 "ground truth is" -- "$TOOL" eval "$T/ds" -W 16 -H 8 --keep-whole-frames
absent U96 "$T/ds/s_key_id5.dat.tmp"

# every documented row was run, and every row run is documented
for id in $(grep -oE '^\| [UD][0-9][0-9] \|' "$DOC" | tr -d '| '); do
    case " $ids " in *" $id "*) pass=$((pass+1)) ;; *) fail=$((fail+1)); echo "FAIL: $id is in $DOC but not tested" ;; esac
done
echo "cli bad inputs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
