#!/bin/sh
# camera_write_test.sh BUILD - camera_capture's outputs (the tool's checked
# output files): a write past a file size limit (ulimit -f, EFBIG) fails with
# status 2 and one message naming the file, the file of the user's that was
# there is unchanged and no temporary is left; bad numbers and an output over
# the capture being read are refused (status 1); SIGTERM stops a capture,
# which leaves the earlier files and no temporary. Run by make camera-check.
B=${1:-build}
CAP=$B/camera_capture
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
ok() { pass=$((pass+1)); }
bad() { fail=$((fail+1)); echo "FAIL camera write: $*"; }
"$B/camera_rawgen" "$T/raw.bin" 60 || { bad "camera_rawgen"; exit 1; }
cp "$T/raw.bin" "$T/raw.orig"
for out in cap.dat live.y4m; do
    echo previous > "$T/$out"
    if [ $out = cap.dat ]; then set -- "$CAP" --file "$T/raw.bin" 20 "$T/cap.dat"
    else set -- "$CAP" --file "$T/raw.bin" 60 - --live "$T/live.y4m" --every 10 --rate 0.6; fi
    ( trap '' XFSZ; ulimit -f 32; exec "$@" ) >"$T/out" 2>"$T/err"; st=$?
    if [ $st -eq 2 ] && [ "$(grep -c '^camera_capture: ' "$T/err")" -eq 1 ] &&
       grep -q "^camera_capture: $T/$out: cannot write: File too large" "$T/err" &&
       [ "$(cat "$T/$out")" = previous ] && [ -z "$(ls -A "$T" | grep '\.tmp$')" ]; then ok
    else bad "$* under ulimit -f 32: status $st: $(cat "$T/err")"; fi
done
# every number is a whole number in its range; the capture read is never an output
for args in "1.5 $T/o.dat" "20 $T/o.dat --every 0" "20 $T/o.dat --report-skip x" "20 $T/o.dat --rate 2" "20 $T/raw.bin"; do
    # shellcheck disable=SC2086
    "$CAP" --file "$T/raw.bin" $args >"$T/out" 2>"$T/err"; st=$?
    [ $st -eq 1 ] && grep -q '^camera_capture: ' "$T/err" && [ ! -e "$T/o.dat" ] && ok || bad "--file raw.bin $args: status $st: $(cat "$T/err")"
done
cmp -s "$T/raw.bin" "$T/raw.orig" && ok || bad "raw.bin replaced"
# SIGTERM during a capture from a stalled source: it dies of the signal, the
# earlier files are as they were, no temporary is left
mkfifo "$T/feed"
{ head -c 130000 "$T/raw.bin"; exec sleep 30; } > "$T/feed" & FEED=$!   # 10 frames, then nothing
echo previous > "$T/sig.dat"; echo previous > "$T/sig.y4m"
"$CAP" --file "$T/feed" 60 "$T/sig.dat" --live "$T/sig.y4m" --every 5 --rate 0.6 >"$T/out" 2>"$T/err" & P=$!
n=0; while [ "$(ls -A "$T" | grep -c '^\.spikerecon-.*\.tmp$')" -lt 2 ] && [ $n -lt 200 ]; do sleep 0.1; n=$((n+1)); done
[ $n -lt 200 ] && ok || bad "the stalled capture never opened its two temporaries"
kill -TERM $P; { wait $P; } 2>/dev/null; st=$?
kill $FEED 2>/dev/null; wait $FEED 2>/dev/null
[ $st -eq 143 ] && [ "$(cat "$T/sig.dat")" = previous ] && [ "$(cat "$T/sig.y4m")" = previous ] &&
    [ -z "$(ls -A "$T" | grep '\.tmp$')" ] && ok || bad "SIGTERM: status $st (want 143), or a file changed or left: $(cat "$T/err")"
echo "camera write: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
