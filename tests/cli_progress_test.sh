#!/bin/sh
# cli_progress_test.sh TOOL - progress and -q/--quiet. With stderr a file
# (not a terminal) progress is plain lines, no carriage return, the last one
# at 100%; on a terminal (a pseudo-terminal from script(1), when it is
# installed) a bar redrawn in place with an ETA, which the MAHTF stages of
# the first frame already move (the library's progress callback); -q prints
# neither progress nor notes, in every command, while errors are still
# printed and results still go to stdout.
TOOL=${1:-build/spikerecon}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
check() { d=$1; shift; if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $d"; fi; }
cr=$(printf '\r')

"$TOOL" demo -q -o "$T/demo.png" >"$T/demo_out" 2>"$T/demo_err"
check "demo -q: nothing on stderr" test ! -s "$T/demo_err"
check "demo -q: results still on stdout" grep -q "PSNR" "$T/demo_out"
"$TOOL" simulate "$T/demo.png" -W 48 -H 32 --frames 40 --seed 2 -o "$T/s.dat" -q 2>"$T/sim_err"
check "simulate -q: no note" test ! -s "$T/sim_err"
"$TOOL" simulate "$T/demo.png" -W 48 -H 32 --frames 40 --seed 2 -o "$T/s2.dat" 2>"$T/sim_err"
check "simulate: its note without -q" grep -q "simulate: wrote" "$T/sim_err"
R="$T/s.dat -W 48 -H 32"

"$TOOL" reconstruct $R --method tfp --from 5 --to 30 -o "$T/a.y4m" 2>"$T/err"
check "stderr a file: no carriage return" test -z "$(grep "$cr" "$T/err")"
check "stderr a file: the last progress line is 26 / 26 frames (100%), with the method" \
    test "$(grep '^reconstruct (tfp): .* frames' "$T/err" | tail -1 | cut -d, -f1)" = "reconstruct (tfp): 26 / 26 frames (100%)"
check "stderr a file: the automatic exposure note" grep -q "automatic exposure" "$T/err"
"$TOOL" reconstruct $R --method tfp --from 5 --to 30 -o "$T/b.y4m" --quiet 2>"$T/err"
check "--quiet: nothing on stderr" test ! -s "$T/err"
check "--quiet: the same video" cmp -s "$T/a.y4m" "$T/b.y4m"
"$TOOL" reconstruct "$T/missing.dat" -W 48 -H 32 -q --at 3 -o "$T/c.png" 2>"$T/err"; st=$?
check "-q: an error is still printed (status $st)" test $st -eq 2 -a -n "$(grep 'missing.dat' "$T/err")"
"$TOOL" info "$T/s.dat" -W 48 -H 32 -q >"$T/out" 2>"$T/err"
check "info -q: the report on stdout, nothing on stderr" test -s "$T/out" -a ! -s "$T/err"
"$TOOL" flow "$T/demo.png" "$T/demo.png" -o "$T/f.flo" -q 2>"$T/err"
check "flow -q: nothing on stderr" test $? -eq 0 -a ! -s "$T/err"

if command -v script >/dev/null 2>&1 && script -qc true /dev/null >/dev/null 2>&1; then
    script -qc "'$TOOL' reconstruct $R --method mahtf --preset fast --rate 0.6 --from 5 --to 12 -o '$T/d.y4m'" /dev/null >"$T/tty" 2>&1
    check "terminal: a bar redrawn in place" grep -q "${cr}reconstruct (mahtf) \[" "$T/tty"
    check "terminal: an ETA, from the stages of the first frame on" grep -q "reconstruct (mahtf) \[\.*\]   [0-9]% 0/8, ETA" "$T/tty"
    check "terminal: the bar ends full" grep -q "reconstruct (mahtf) \[####################\] 100% 8/8" "$T/tty"
    script -qc "'$TOOL' reconstruct $R --method mahtf --preset fast --rate 0.6 --from 5 --to 12 -o '$T/e.y4m' -q" /dev/null >"$T/tty" 2>&1
    check "terminal, -q: nothing" test ! -s "$T/tty"
else
    echo "cli_progress_test: no script(1): the terminal cases did not run"
fi
echo "cli progress: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
