#!/bin/sh
# cli_flow_test.sh - checks of `spikerecon flow`. Usage: sh tests/cli_flow_test.sh build/spikerecon
# Exit status 0 when every check passes. Needs only the tool and POSIX od/awk.
tool=${1:?usage: cli_flow_test.sh path/to/spikerecon}
dir=$(mktemp -d "${TMPDIR:-/tmp}/cli_flow.XXXXXX") || exit 1
trap 'rm -rf "$dir"' EXIT
fail=0
check() { # check "what" expected_status actual_status
    if [ "$2" != "$3" ]; then echo "FAIL cli flow: $1: exit $3, expected $2"; fail=1; fi
}
# two 48x32 gray PNGs, the second moved right by 1 px: ground truths of the
# simulator watching the demo picture (so the test needs only the tool itself)
"$tool" demo -o "$dir/demo.png" >/dev/null || { echo "FAIL cli flow: demo"; exit 1; }
"$tool" simulate "$dir/demo.png" -W 48 -H 32 --frames 2 --vx 1 --gt-at 0,1 --gt-prefix "$dir/g" -o "$dir/s.dat" 2>/dev/null &&
"$tool" simulate "$dir/demo.png" -W 24 -H 16 --frames 1 --gt-at 0 --gt-prefix "$dir/small" -o "$dir/s2.dat" 2>/dev/null ||
    { echo "FAIL cli flow: simulate"; exit 1; }
mv "$dir/g0.png" "$dir/a.png"; mv "$dir/g1.png" "$dir/b.png"; mv "$dir/small0.png" "$dir/c.png"
printf 'not a png at all' > "$dir/bad.png"
"$tool" flow 2>/dev/null; check "no arguments" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" 2>/dev/null; check "no -o" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" -o 2>/dev/null; check "-o without a value" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" -o "$dir/x.flo" --frobnicate 2>/dev/null; check "unknown option" 1 $?
"$tool" flow "$dir/a.png" "$dir/missing.png" -o "$dir/x.flo" 2>/dev/null; check "missing image" 2 $?
"$tool" flow "$dir/a.png" "$dir/bad.png" -o "$dir/x.flo" 2>/dev/null; check "unreadable image" 2 $?
"$tool" flow "$dir/a.png" "$dir/c.png" -o "$dir/x.flo" 2>/dev/null; check "size mismatch" 2 $?
[ -e "$dir/x.flo" ] && { echo "FAIL cli flow: output written after a failure"; fail=1; }
msg=$("$tool" flow "$dir/a.png" "$dir/bad.png" -o "$dir/x.flo" 2>&1)
case "$msg" in *bad.png*) ;; *) echo "FAIL cli flow: message does not name the file: $msg"; fail=1 ;; esac
"$tool" flow "$dir/a.png" "$dir/b.png" -o "$dir/x.flo" --vis "$dir/x.png"; check "success" 0 $?
# the .flo: tag 202021.25, 48x32, 12 + 8*w*h bytes, and u near 1 px inside
tag=$(od -A n -t f4 -N 4 "$dir/x.flo" | tr -d ' ')
size=$(od -A n -t d4 -j 4 -N 8 "$dir/x.flo" | tr -s ' ' | sed 's/^ //')
bytes=$(wc -c < "$dir/x.flo")
meanu=$(od -A n -v -t f4 -j 12 "$dir/x.flo" | tr -s ' ' '\n' | grep -v '^$' |
        awk 'NR % 2 == 1 { i = (NR - 1) / 2; x = i % 48; y = int(i / 48); if (x >= 8 && x < 40 && y >= 8 && y < 24) { s += $1; n++ } }
             END { if (n) printf "%.3f", s / n }')
if [ "$tag" != "202021.25" ] || [ "$size" != "48 32" ] || [ "$bytes" -ne $((12 + 8 * 48 * 32)) ] ||
   ! awk -v m="$meanu" 'BEGIN { exit !(m > 0.8 && m < 1.2) }'; then
    echo "FAIL cli flow: bad .flo (tag '$tag', size '$size', $bytes bytes, mean u '$meanu')"; fail=1
fi
[ -s "$dir/x.png" ] || { echo "FAIL cli flow: no --vis picture"; fail=1; }
ls -A "$dir" | grep -q '\.tmp$' && { echo "FAIL cli flow: temporary file left behind"; fail=1; }
[ $fail = 0 ] && echo "cli flow: all checks passed"
exit $fail
