#!/bin/sh
# cli_full_disk_test.sh TOOL - real write failures of every kind of output:
#  1. a full disk: a 64 KiB tmpfs (needs root; CI runs as root and sets
#     SPKR_TEST_AS_ROOT=1, which makes a tmpfs that cannot be mounted a
#     failure; elsewhere that part is said to be skipped, loudly);
#  2. a file size limit (ulimit -f, SIGXFSZ ignored: EFBIG), for anyone.
# Each output that cannot be written: status 2, one message naming the file
# and the reason, the file of the user's that was there before unchanged, no
# temporary left, and the space given back. minimal (beside TOOL) too.
TOOL=${1:-build/spikerecon}
case "$TOOL" in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
MINIMAL=$(dirname "$TOOL")/minimal
T=$(mktemp -d)
MOUNTED=
trap 'if [ -n "$MOUNTED" ]; then umount "$T/full"; fi; rm -rf "$T"' EXIT
cd "$T" || exit 1
pass=0; fail=0
ok() { pass=$((pass+1)); }
bad() { fail=$((fail+1)); echo "FAIL full disk: $*"; }

# inputs (on the ordinary disk): the demo picture, spikes of 400x160 and 96x64
"$TOOL" demo -o demo.png >/dev/null 2>&1 &&
"$TOOL" simulate demo.png -W 400 -H 160 --frames 30 --seed 1 -o s.dat 2>/dev/null &&
"$TOOL" simulate demo.png -W 96 -H 64 --frames 30 --seed 1 -o small.dat --gt-at 3,4 --gt-prefix g 2>/dev/null &&
"$TOOL" simulate demo.png -W 400 -H 250 --frames 30 --seed 1 -o pku.dat 2>/dev/null ||
    { bad "cannot make the inputs"; exit 1; }

# check DIR REASON FILES -- command...: the command fails with status 2 and one
# message "[program: ]DIR/<one of FILES>: cannot write: REASON"; each of FILES
# (made "previous" before; +NAME: absent before) is as it was, and DIR has no
# temporary
check() {
    dir=$1; reason=$2; files=$3; shift 4
    for f in $files; do case $f in +*) ;; *) echo "previous" > "$dir/$f" ;; esac; done
    "$@" >out 2>err; st=$?
    good=1
    [ $st -eq 2 ] || good=0
    [ "$(grep -c ': cannot write: ' err)" -eq 1 ] || good=0
    named=0
    for f in $files; do
        name=${f#+}
        grep -qE "^((spikerecon|minimal): )?$dir/$name: cannot write: $reason" err && named=1
        case $f in +*) [ ! -e "$dir/$name" ] || good=0 ;; *) [ "$(cat "$dir/$f")" = previous ] || good=0 ;; esac
    done
    [ $named -eq 1 ] || good=0
    [ -z "$(ls -A "$dir" | grep '\.tmp$')" ] || good=0
    if [ $good -eq 1 ]; then ok; else bad "$* -> status $st, files $(ls -A "$dir" | tr '\n' ' '), message: $(cat err)"; fi
    for f in $files; do rm -f "$dir/${f#+}"; done
}
# every kind of output, each larger than the room left (PNG 400x160 ~60 kB,
# y4m and .dat 64 kB a frame, .flo 49 kB, the demo 110 kB, a PGM 100 kB)
all_outputs() { # all_outputs DIR REASON
    d=$1; r=$2
    check "$d" "$r" "a.png" -- "$TOOL" reconstruct s.dat -W 400 -H 160 --method tfp --rate 0.6 --at 10 -o "$d/a.png"
    check "$d" "$r" "r10.png r11.png" -- "$TOOL" reconstruct s.dat -W 400 -H 160 --method tfp --rate 0.6 --from 10 --to 11 -o "$d/r%d.png"
    check "$d" "$r" "v.y4m" -- "$TOOL" reconstruct s.dat -W 400 -H 160 --method tfp --rate 0.6 --from 10 --to 11 -o "$d/v.y4m"
    check "$d" "$r" "x.dat" -- "$TOOL" simulate demo.png -W 400 -H 160 --frames 10 -o "$d/x.dat"
    check "$d" "$r" "x.dat gt2.png" -- "$TOOL" simulate demo.png -W 400 -H 160 --frames 10 -o "$d/x.dat" --gt-at 2 --gt-prefix "$d/gt"
    check "$d" "$r" "f.flo f.png" -- "$TOOL" flow g3.png g4.png -o "$d/f.flo" --vis "$d/f.png"
    check "$d" "$r" "demo.png" -- "$TOOL" demo -o "$d/demo.png"
    if [ -x "$MINIMAL" ]; then check "$d" "$r" "m.pgm" -- "$MINIMAL" pku.dat 10 "$d/m.pgm"
    else echo "cli full disk: $MINIMAL not built here: minimal not checked (make test checks it)"; fi
}

# --- 1. a full 64 KiB tmpfs ------------------------------------------------------
mkdir full
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=64k tmpfs full 2>/dev/null; then
    MOUNTED=1
    # full but for 8 kB: a filler of all the rest
    head -c 1048576 /dev/zero > full/filler 2>/dev/null
    room=$(( $(wc -c < full/filler) - 8192 ))
    rm full/filler; head -c $room /dev/zero > full/filler
    before=$(df -k full | awk 'NR == 2 { print $3 }')
    all_outputs full "No space left on device"
    # a range whose first frames fit: they are removed again with the frame that did not
    rm full/filler; head -c $((room - 16384)) /dev/zero > full/filler
    # (the message names a later frame: t3.png was written, then removed)
    check full "No space left on device" "+t3.png +t4.png +t5.png +t6.png +t7.png +t8.png +t9.png +t10.png +t11.png +t12.png" -- \
        "$TOOL" reconstruct small.dat -W 96 -H 64 --method tfp --rate 0.6 --from 3 --to 12 -o full/t%d.png
    grep -q "full/t3.png" err && bad "the range failed at its first frame: the room left was too small for the test"
    rm full/filler; head -c $room /dev/zero > full/filler
    after=$(df -k full | awk 'NR == 2 { print $3 }')
    [ "$before" = "$after" ] && ok || bad "the space used went from $before to $after kB: something was left"
    # and with room, the same commands work
    rm full/filler
    "$TOOL" reconstruct small.dat -W 96 -H 64 --method tfp --rate 0.6 --from 3 --to 4 -o full/t%d.png 2>/dev/null &&
        [ -s full/t3.png ] && [ -s full/t4.png ] && ok || bad "with room, the range was not written"
elif [ -n "${SPKR_TEST_AS_ROOT:-}" ]; then
    bad "a 64 KiB tmpfs could not be mounted (SPKR_TEST_AS_ROOT is set: this part must run)"
else
    echo "cli full disk: SKIPPED the full-disk part: a 64 KiB tmpfs needs root (CI runs it; the ulimit part runs below)"
fi

# --- 2. a file size limit: writes past 16 kB fail with EFBIG ---------------------
mkdir lim
(
    trap '' XFSZ
    ulimit -f 32 || exit 3 # 32 blocks: 16 kB (dash) or 32 kB (bash); every output above is larger
    all_outputs lim "File too large"
    echo "$pass $fail" > counts # the counts went on from ours
)
if [ -f counts ]; then read -r pass fail < counts; else bad "ulimit -f could not be set"; fi

echo "cli full disk: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
