#!/bin/sh
# camera_write_test.sh BUILD - camera_capture's outputs (the tool's checked
# output files): a write past a file size limit (ulimit -f, EFBIG) fails with
# status 2 and one message naming the file, the file of the user's that was
# there is unchanged and no temporary is left; bad numbers and an output over
# the capture being read are refused (status 1). Run by make camera-check.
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
echo "camera write: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
