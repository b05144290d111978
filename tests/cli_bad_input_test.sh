#!/bin/sh
# cli_bad_input_test.sh TOOL - every row of docs/bad-inputs.md, run: each bad
# input must give its exit status (1 bad usage, 2 bad data) and a one-line
# message containing the documented text, and leave no output file (nor a
# .tmp) behind. The table and this script must list the same rows: a row in
# one and not the other fails the test.
TOOL=${1:-build/spikerecon}
DOC=$(dirname "$0")/../docs/bad-inputs.md
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0; ids=""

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
mkdir "$T/dir.dat" "$T/r0"
echo "not an image" > "$T/bad.png"
: > "$T/empty.png"
head -c 16777217 /dev/zero > "$T/huge.dat"
cp "$S" "$T/s.orig"; cp "$T/img.pgm" "$T/img.orig"
echo "mine" > "$T/taken.png.tmp"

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
row U22 1 "--seed: '-1' is not a number" -- "$TOOL" simulate "$T/img.pgm" -o "$T/u.dat" --seed -1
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
row U43 1 "usage: spikerecon demo" -- "$TOOL" demo --bogus
row U50 1 "--preset: 'turbo' is not a valid choice" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --preset turbo
row U51 1 "--interp: 'nearest' is not a valid choice" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --interp nearest
row U52 1 "--prelim: 'raw' is not a valid choice" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 5 -o "$T/u.png" --prelim raw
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
row D13 2 "dir.dat: cannot write" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/dir.dat"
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
row D38 2 "taken.png.tmp exists" -- "$TOOL" reconstruct "$S" -W 16 -H 16 --at 1 -o "$T/taken.png"
[ "$(cat "$T/taken.png.tmp")" = "mine" ] && [ ! -e "$T/taken.png" ] && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL D38: taken.png.tmp replaced, or taken.png written"; }
rm -f "$T/taken.png.tmp"
if [ -c /dev/full ]; then
    row D39 2 "stdout: cannot write: No space left on device" -- sh -c "'$TOOL' reconstruct '$S' -W 16 -H 16 --method tfp --from 1 --to 3 -o - >/dev/full"
else ids="$ids D39"; echo "cli bad inputs: no /dev/full here, D39 not run"; fi
# formerly D08: more than 2^24 (SPKR_MAX_FRAMES) frames is no longer an error; info streams them
"$TOOL" info "$T/huge.dat" -W 8 -H 1 >"$T/out" 2>"$T/err" && grep -qF "16777217 frames" "$T/out" && pass=$((pass+1)) ||
    { fail=$((fail+1)); echo "FAIL: info of huge.dat (2^24 + 1 frames) did not give 16777217 frames"; cat "$T/err"; }
absent D09-39 "$T/d.png" "$T/d40.png" "$T/d49.png" "$T/d.y4m" "$T/nodir" "$T/r0/x.png"
row D17 2 "nope.png: cannot read image (Unable to open file)" -- "$TOOL" simulate "$T/nope.png" -o "$T/d.dat"
row D18 2 "bad.png: cannot read image" -- "$TOOL" simulate "$T/bad.png" -o "$T/d.dat"
row D19 2 "empty.png: cannot read image" -- "$TOOL" simulate "$T/empty.png" -o "$T/d.dat"
row D20 2 "dir.dat: cannot read image" -- "$TOOL" simulate "$T/dir.dat" -o "$T/d.dat"
row D21 2 "nodir/d.dat: cannot write" -- "$TOOL" simulate "$T/img.pgm" -o "$T/nodir/d.dat" --frames 10 --gt-at 5 --gt-prefix "$T/gt"
row D22 2 "dir.dat: cannot write" -- "$TOOL" simulate "$T/img.pgm" -o "$T/dir.dat" --frames 10
row D23 2 "nodir/gt5.png: cannot write ground truth" -- "$TOOL" simulate "$T/img.pgm" -o "$T/d.dat" --frames 10 --gt-at 5 --gt-prefix "$T/nodir/gt"
row D24 2 "nodir/demo.png: cannot write" -- "$TOOL" demo -o "$T/nodir/demo.png"
absent D17-24 "$T/d.dat" "$T/gt5.png"
# --- flow ---------------------------------------------------------------------
F1="$T/img.pgm"; F2="$T/img2.pgm"
row U44 1 "flow: usage: flow A.png B.png -o FLOW.flo" -- "$TOOL" flow
row U45 1 "flow: usage: flow A.png B.png -o FLOW.flo" -- "$TOOL" flow "$F1" "$F2"
row U46 1 "flow: -o needs a file name" -- "$TOOL" flow "$F1" "$F2" -o
row U47 1 "flow: --vis needs a file name" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --vis
row U48 1 "flow: unknown option '--bogus'" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --bogus
row U49 1 "flow: more than two input images" -- "$TOOL" flow "$F1" "$F2" "$F1" -o "$T/v.flo"
row D25 2 "nope.png: cannot read image" -- "$TOOL" flow "$F1" "$T/nope.png" -o "$T/v.flo"
row D26 2 "bad.png: cannot read image" -- "$TOOL" flow "$T/bad.png" "$F2" -o "$T/v.flo"
row D27 2 "img.pgm is 16x16 but" -- "$TOOL" flow "$F1" "$T/odd.pgm" -o "$T/v.flo"
row D28 2 "nodir/v.flo: cannot write" -- "$TOOL" flow "$F1" "$F2" -o "$T/nodir/v.flo"
row D29 2 "dir.dat: cannot write" -- "$TOOL" flow "$F1" "$F2" -o "$T/dir.dat"
row D30 2 "nodir/v.png: cannot write the flow picture" -- "$TOOL" flow "$F1" "$F2" -o "$T/v.flo" --vis "$T/nodir/v.png"
absent U44-D30 "$T/v.flo"
[ -d "$T/dir.dat" ] && pass=$((pass+1)) || { fail=$((fail+1)); echo "FAIL: dir.dat replaced"; }

# eval (docs/datasets.md): a data set of one file, s_key_id5.dat with its truth beside it
mkdir "$T/ds" "$T/nogt"; cp "$S" "$T/ds/s_key_id5.dat"; cp "$T/img.pgm" "$T/ds/s_key_id5.png"; cp "$S" "$T/nogt/s_key_id5.dat"
row U63 1 "usage: spikerecon eval" -- "$TOOL" eval
row U64 1 "--method: 'magic' is not one of" -- "$TOOL" eval "$T/ds" -W 16 -H 16 --methods tfp,magic
row U65 1 "--shard: '3/2' is not K/N with 0 <= K < N" -- "$TOOL" eval "$T/ds" -W 16 -H 16 --shard 3/2
row U66 1 "--csv: " -- "$TOOL" eval "$T/ds" -W 16 -H 16 --csv "$T/ds/s_key_id5.dat"
row D43 2 "does not end in _key_idK" -- "$TOOL" eval "$S" -W 16 -H 16
row D40 2 "no ground truth" -- "$TOOL" eval "$T/nogt" -W 16 -H 16
row D41 2 "img.pgm: not a CSV of" -- "$TOOL" eval --merge "$T/img.pgm"
row D42 2 "ground truth is" -- "$TOOL" eval "$T/ds" -W 16 -H 8 --keep-whole-frames
absent U66 "$T/ds/s_key_id5.dat.tmp"

# every documented row was run, and every row run is documented
for id in $(grep -oE '^\| [UD][0-9][0-9] \|' "$DOC" | tr -d '| '); do
    case " $ids " in *" $id "*) pass=$((pass+1)) ;; *) fail=$((fail+1)); echo "FAIL: $id is in $DOC but not tested" ;; esac
done
echo "cli bad inputs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
