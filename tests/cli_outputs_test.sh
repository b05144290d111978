#!/bin/sh
# cli_outputs_test.sh TOOL - what -o means for every kind of name (issue 11):
# a FIFO, /dev/null and /dev/stdout are written in place and never replaced;
# a symbolic link to a file writes that file (the link stays); a file that is
# replaced keeps its permissions; names of 252-255 bytes work for every
# output; patterns (%%, widths; a lone % refused before any work); a failed
# command leaves every earlier file as it was (also the frames of a range); a
# signal stops a command, which removes its temporaries and dies of it (also
# `info` on an endless input); image formats accepted; bounded streams.
TOOL=${1:-build/spikerecon}
case "$TOOL" in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
T=$(mktemp -d)
BG=
trap 'if [ -n "$BG" ]; then kill "$BG" 2>/dev/null; fi; rm -rf "$T"' EXIT
cd "$T" || exit 1
pass=0; fail=0
check() { # check DESCRIPTION test-expression...
    d=$1; shift
    if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL cli outputs: $d"; cat err 2>/dev/null; fi
}
no_temps() { [ -z "$(find "$T" -name '.spikerecon-*.tmp')" ]; }
mode() { ls -ld "$1" | cut -c1-10; }

pgm() { # pgm W H MUL: a W x H gray image, pixel i = i * MUL mod 256
    printf 'P5\n%d %d\n255\n' "$1" "$2"
    i=0; while [ $i -lt $(($1 * $2)) ]; do printf "\\$(printf '%03o' $((i * $3 % 256)))"; i=$((i+1)); done
}
pgm 16 16 1 > img.pgm; pgm 16 16 7 > img2.pgm
"$TOOL" simulate img.pgm -o s.dat --frames 50 --seed 1 2>/dev/null || { echo "FAIL cli outputs: simulate"; exit 1; }
R="s.dat -W 16 -H 16 --method tfp --rate 0.6"
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o ref.png 2>/dev/null && "$TOOL" reconstruct $R --from 20 --to 24 -o ref.y4m 2>/dev/null ||
    { echo "FAIL cli outputs: reference outputs"; exit 1; }

# --- outputs that are not regular files: written in place, never replaced ----------
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o /dev/null 2>err
check "-o /dev/null: status 0, still the device" test $? -eq 0 -a -c /dev/null
mkfifo pipe.png pipe.y4m
cat pipe.png > got.png & BG=$!
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o pipe.png 2>err; st=$?
wait "$BG"; BG=
check "-o FIFO: the PNG goes through it" test $st -eq 0 -a -p pipe.png
check "-o FIFO: the same bytes" cmp -s got.png ref.png
cat pipe.y4m > got.y4m & BG=$!
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --from 20 --to 24 -o pipe.y4m 2>err; st=$?
wait "$BG"; BG=
check "-o FIFO.y4m: the video goes through it, the same bytes" test $st -eq 0 -a -p pipe.y4m
check "-o FIFO.y4m: the same bytes" cmp -s got.y4m ref.y4m
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o /dev/stdout 2>err | cat > piped.png
check "-o /dev/stdout into a pipe: the same bytes" cmp -s piped.png ref.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o /dev/stdout > redirected.png 2>err
check "-o /dev/stdout onto a file: the file gets the PNG" cmp -s redirected.png ref.png
check "no temporaries after the special outputs" no_temps

# --- symbolic links and existing files -----------------------------------------------
mkdir other
echo "old" > other/target.png
ln -s other/target.png link.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o link.png 2>err
check "-o link: the link stays a link to its target" test -L link.png -a "$(readlink link.png)" = other/target.png
check "-o link: the target gets the PNG" cmp -s other/target.png ref.png
echo "mine" > keep.png; chmod 600 keep.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o keep.png 2>err
check "a replaced file keeps its permissions" test "$(mode keep.png)" = "-rw-------"
check "a replaced file has the new bytes" cmp -s keep.png ref.png
echo "old" > first.png; ln first.png alias.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o first.png 2>err
check "a file with a second name is replaced by a new file: the other name keeps the old bytes" \
    test "$(cat alias.png)" = old -a "$(cmp -s first.png ref.png && echo same)" = same
# an existing NAME.tmp that is a symbolic link (the temporary name of older
# versions) is never followed: its target stays, the output is written
echo "not yours" > victim
ln -s victim out.png.tmp
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o out.png 2>err
check "-o out.png beside a link out.png.tmp: the link's target is untouched" \
    test "$(cat victim)" = "not yours" -a -L out.png.tmp -a "$(readlink out.png.tmp)" = victim
check "-o out.png beside a link out.png.tmp: out.png is written" cmp -s out.png ref.png
check "no temporaries after the links" no_temps

# --- names of 252-255 bytes, for every kind of output ------------------------------
for len in 252 253 254 255; do
    stem=$(printf "%0$((len - 4))d" 0)
    # shellcheck disable=SC2086
    "$TOOL" reconstruct $R --at 20 -o "$stem.png" 2>err && cmp -s "$stem.png" ref.png
    check "a $len-byte PNG name" test $? -eq 0
    # shellcheck disable=SC2086
    "$TOOL" reconstruct $R --from 20 --to 24 -o "$stem.y4m" 2>err && cmp -s "$stem.y4m" ref.y4m
    check "a $len-byte y4m name" test $? -eq 0
    "$TOOL" simulate img.pgm --frames 3 -o "$stem.dat" --gt-at 1 --gt-prefix "$(printf "%0$((len - 5))d" 1)" 2>err
    check "a $len-byte .dat name and ground truth" test $? -eq 0 -a -s "$stem.dat" -a -s "$(printf "%0$((len - 5))d" 1)1.png"
    "$TOOL" flow img.pgm img2.pgm -o "$stem.flo" --vis "$(printf "%0$((len - 4))d" 2).png" 2>err
    check "a $len-byte .flo and picture name" test $? -eq 0 -a -s "$stem.flo" -a -s "$(printf "%0$((len - 4))d" 2).png"
    rm -f 0* 1* 2*
done
"$TOOL" demo -o "$(printf '%0251d' 0).png" >/dev/null 2>err
check "a 255-byte demo name" test $? -eq 0 -a -s "$(printf '%0251d' 0).png"
check "no temporaries after the long names" no_temps

# --- patterns and plain names ------------------------------------------------------
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o '50%%.png' 2>err
check "one frame: %% is a literal %" cmp -s '50%.png' ref.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o 'a%%%%b.png' 2>err
check "one frame: %%%% is two literal %" cmp -s 'a%%b.png' ref.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o '7%.png' 2>err
check "one frame: a lone % is refused (status 1), nothing written" test $? -eq 1 -a ! -e '7%.png'
# a name refused before any work: the spike file is not even opened (it does
# not exist: that would be status 2)
"$TOOL" reconstruct missing.dat -W 16 -H 16 --at 20 -o 'f%999999999d.png' 2>err
check "one frame: a 9-digit width is refused before the input is opened" test $? -eq 1
"$TOOL" reconstruct missing.dat -W 16 -H 16 --from 20 --to 30 -o 'f%999999999d.png' 2>err
check "a range: a 9-digit width is refused before the input is opened" test $? -eq 1
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --from 20 --to 24 -o 'y%d.y4m' 2>err
check "a video's name is plain: its % stays" cmp -s 'y%d.y4m' ref.y4m
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --at 20 -o 'one_%04d.png' 2>err
check "one frame: a pattern takes the poll" cmp -s one_0020.png ref.png
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --from 20 --to 21 -o 'p%%_%02d.png' 2>err
check "a range: %% is a literal %" test -s 'p%_20.png' -a -s 'p%_21.png'
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --from 9 --to 10 -o 'w%3d.png' 2>err
check "a range: %3d pads with spaces" test -s 'w  9.png' -a -s 'w 10.png'
# shellcheck disable=SC2086
"$TOOL" reconstruct $R --from 20 --to 20 -o 'x%099d.png' 2>err
check "a range: a width of 99 digits" test -s "x$(printf '%099d' 20).png"

# --- a failure leaves every earlier file as it was ---------------------------------
for t in 40 45 49; do echo "old $t" > "z_$t.png"; done
"$TOOL" reconstruct - -W 16 -H 16 --method tfp --from 40 --to 60 --step 5 -o 'z_%d.png' < s.dat 2>err
check "a range past the end of stdin fails" test $? -eq 2
check "a failed range: the frames that were there are unchanged" \
    test "$(cat z_40.png)" = "old 40" -a "$(cat z_45.png)" = "old 45" -a ! -e z_50.png
echo "old video" > v.y4m; echo "old truth" > gt_3.png
"$TOOL" simulate img.pgm --frames 5 -o img.pgm --gt-at 3 2>err
check "simulate over its own image: refused, the ground truth's file unchanged" test $? -eq 1 -a "$(cat gt_3.png)" = "old truth"
check "no temporaries after the failures" no_temps

# --- signals: the command stops, removes its temporaries and dies of the signal ----
mkfifo feed
{ head -c 640 s.dat; exec sleep 30; } > feed & BG=$!   # 20 frames, then nothing
echo "old" > sig.y4m
"$TOOL" reconstruct - -W 16 -H 16 --method tfp --from 0 --to 40 -o sig.y4m < feed 2>err & P=$!
n=0; while [ -z "$(find . -name '.spikerecon-*.tmp')" ] && [ $n -lt 200 ]; do sleep 0.1; n=$((n+1)); done
check "reconstruct from a stalled pipe has opened its temporary" test -n "$(find . -name '.spikerecon-*.tmp')"
kill -TERM $P; { wait $P; } 2>/dev/null; st=$?
kill "$BG" 2>/dev/null; wait "$BG" 2>/dev/null; BG=
check "SIGTERM: reconstruct dies of it (status $st)" test $st -eq 143
check "SIGTERM: the older video unchanged, no temporary" test "$(cat sig.y4m)" = old -a -z "$(find . -name '.spikerecon-*.tmp')"
timeout -s KILL 60 "$TOOL" info /dev/zero -W 400 -H 250 --max-frames 2147483647 2>err & P=$!
sleep 1; kill -TERM $P; { wait $P; } 2>/dev/null; st=$?   # (before its handler is set, TERM kills it too)
check "SIGTERM stops info on an endless input (status $st: 143, not 137 from timeout)" test $st -eq 143

# --- image formats accepted --------------------------------------------------------
{ printf 'P5\n4 2\n65535\n'; printf '\000\000\377\377\200\000\100\000\000\001\377\000\020\020\000\377'; } > deep.pgm
{ printf 'P6\n4 2\n255\n'; head -c 24 s.dat; } > rgb.ppm
{ printf 'P5\n# a comment\n4 2 # another\n15\n'; printf '\000\001\002\003\004\005\006\017'; } > small.pgm
for f in deep.pgm rgb.ppm small.pgm ref.png; do
    "$TOOL" simulate "$f" --frames 2 -o "$f.dat" 2>err
    check "$f is accepted" test $? -eq 0 -a -s "$f.dat"
done
"$TOOL" flow ref.png img.pgm -o mixed.flo 2>err
check "PNG and PGM of one size flow together" test $? -eq 0 -a -s mixed.flo

# --- bounded streams: memory does not grow with the stream ---------------------------
if (ulimit -v 300000; "$TOOL" --version; exit $?) >/dev/null 2>&1; then # (not exec: an abort is reported to /dev/null)
    (ulimit -v 300000; "$TOOL" info /dev/zero -W 400 -H 250 --max-frames 30000) 2>err
    check "info of 30000 frames (375 MB) of /dev/zero within 300 MB of address space: stopped at --max-frames" \
        grep -q "/dev/zero: more than 30000 frames" err
else
    echo "cli outputs: $TOOL does not run within 300 MB of address space (a sanitizer build): the memory check is left to make test"
fi
"$TOOL" info /dev/zero -W 8 -H 1 2>err
check "info of /dev/zero stops at the default --max-frames" grep -q "/dev/zero: more than 16777216 frames" err
"$TOOL" info - -W 16 -H 16 --max-frames 50 < s.dat > info.txt 2>err
check "a stream of exactly --max-frames frames is read" grep -q "50 frames" info.txt

echo "cli outputs: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
