#!/bin/sh
# write_fail_test.sh HOOKED - every output of the tool, failing at every byte
# offset, without root: HOOKED is the tool built with tests/write_hook.c
# (make build/spikerecon_hooked), whose SPKR_TEST_IO makes the output
# module's write, fsync, close or rename fail (a disk filling up at byte N,
# short writes, EINTR, ...). For each command and each N below the bytes it
# writes: status 2, one message naming one of its outputs and the reason,
# every output as it was before (a file of the user's, or none), and no
# temporary left; at N = all of them, the same bytes as a normal run.
TOOL=${1:-build/spikerecon_hooked}
case "$TOOL" in /*) ;; *) TOOL=$(pwd)/$TOOL ;; esac
[ -x "$TOOL" ] || { echo "FAIL write-fail: $TOOL not built (make build/spikerecon_hooked)"; exit 1; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1
pass=0; fail=0
ok() { pass=$((pass+1)); }
bad() { fail=$((fail+1)); echo "FAIL write-fail: $*"; }

# inputs: 8x8 gradients (binary PGM), 30 polls of the first (small outputs:
# every byte offset is a run of the tool)
pgm() { # pgm W H MUL: a W x H gray image, pixel i = i * MUL mod 256
    printf 'P5\n%d %d\n255\n' "$1" "$2"
    i=0; while [ $i -lt $(($1 * $2)) ]; do printf "\\$(printf '%03o' $((i * $3 % 256)))"; i=$((i+1)); done
}
pgm 8 8 4 > img.pgm; pgm 8 8 7 > b8.pgm
"$TOOL" simulate img.pgm -o s.dat --frames 30 --seed 1 2>/dev/null || { bad "cannot simulate the input"; exit 1; }
mkdir out ref

# the outputs of a case: files under out/ ("stdout": what went to stdout)
# (shell built-ins where they do: thousands of runs)
prepare() { # prepare N OUTPUTS...: before a run, each output is a file of the user's (N even) or absent (N odd)
    n=$1; shift
    for f in "$@"; do
        [ "$f" = stdout ] && continue
        if [ $((n % 2)) -eq 0 ]; then echo "previous $f" > "out/$f"; elif [ -e "out/$f" ]; then rm -f "out/$f"; fi
    done
}
unchanged() { # unchanged N OUTPUTS...: as prepare left them
    n=$1; shift
    for f in "$@"; do
        [ "$f" = stdout ] && continue
        if [ $((n % 2)) -eq 0 ]; then line=; read -r line < "out/$f" || true; [ "$line" = "previous $f" ] || return 1
        else [ ! -e "out/$f" ] || return 1; fi
    done
}
temps() { for t in out/.spikerecon-*.tmp; do [ -e "$t" ] || [ -L "$t" ] && echo "$t"; done; }
same_as_ref() { # same_as_ref OUTPUTS...
    for f in "$@"; do
        if [ "$f" = stdout ]; then cmp -s stdout.bin ref/stdout || return 1; else cmp -s "out/$f" "ref/$f" || return 1; fi
    done
}
one_message() { # one_message REASON OUTPUTS...: one line "spikerecon: <an output>: cannot write: REASON"
    reason=$1; shift; count=0; hit=1
    while IFS= read -r line; do
        case "$line" in "spikerecon: "*) count=$((count+1)) ;; *) continue ;; esac
        for f in "$@"; do
            name="out/$f"; [ "$f" = stdout ] && name=stdout
            [ "$line" = "spikerecon: $name: cannot write: $reason" ] && hit=0
        done
    done < err
    [ $count -eq 1 ] && [ $hit -eq 0 ]
}

# case NAME OUTPUTS -- command...: the whole check of one command
case_() {
    name=$1; outs=$2; shift 3
    rm -rf out/* ref/* out/.spikerecon-*
    SPKR_TEST_IO= "$@" >stdout.bin 2>err || { bad "$name: the normal run failed: $(cat err)"; return; }
    total=0
    for f in $outs; do
        if [ "$f" = stdout ]; then cp stdout.bin ref/stdout; else cp "out/$f" "ref/$f"; fi
        total=$((total + $(wc -c < "ref/${f}" | tr -d ' ')))
    done
    # a disk that fills up at every byte offset
    n=0; nfail=0
    while [ $n -lt $total ]; do
        # shellcheck disable=SC2086
        prepare $n $outs
        SPKR_TEST_IO=write=$n "$@" >stdout.bin 2>err; st=$?
        # shellcheck disable=SC2086
        if [ $st -ne 2 ] || ! one_message "No space left on device" $outs || ! unchanged $n $outs || [ -n "$(temps)" ]; then
            nfail=$((nfail+1))
            [ $nfail -le 3 ] && bad "$name: failing at byte $n of $total: status $st, outputs or message wrong: $(cat err)"
        fi
        n=$((n+1))
    done
    [ $nfail -eq 0 ] && ok
    # shellcheck disable=SC2086
    prepare 0 $outs
    SPKR_TEST_IO=write=$total "$@" >stdout.bin 2>err && same_as_ref $outs && ok || bad "$name: with room for all $total bytes: $(cat err)"
    # writes that write less than asked, or are interrupted, still give the same bytes
    for m in short eintr; do
        # shellcheck disable=SC2086
        prepare 1 $outs
        SPKR_TEST_IO=$m "$@" >stdout.bin 2>err && same_as_ref $outs && ok || bad "$name: $m writes: $(cat err)"
    done
    # a write of nothing, a failed fsync, close or first rename: status 2, all as it was
    # (stdout is written in place: no fsync, close or rename of it)
    for m in zero:"a write wrote nothing" fsync:"Input/output error" close:"Input/output error" rename=1:"Input/output error"; do
        mode=${m%%:*}; reason=${m#*:}
        # shellcheck disable=SC2086
        prepare 0 $outs
        SPKR_TEST_IO=$mode "$@" >stdout.bin 2>err; st=$?
        if [ "$outs" = stdout ] && [ "$mode" != zero ]; then
            [ $st -eq 0 ] && ok || bad "$name: $mode on stdout: status $st: $(cat err)"; continue
        fi
        if [ "$mode" = rename=1 ]; then reason="Input/output error (renaming its temporary"; fi
        # shellcheck disable=SC2086
        if [ $st -eq 2 ] && unchanged 0 $outs && [ -z "$(temps)" ] && grep -q "^spikerecon: .*: cannot write: $reason" err; then ok
        else bad "$name: $mode: status $st: $(cat err)"; fi
    done
}

R="-W 8 -H 8 --method tfp --rate 0.6 --workers 1"
# shellcheck disable=SC2086
case_ "reconstruct one PNG" "a.png" -- "$TOOL" reconstruct s.dat $R --at 10 -o out/a.png
# shellcheck disable=SC2086
case_ "reconstruct a range of PNGs" "r10.png r11.png" -- "$TOOL" reconstruct s.dat $R --from 10 --to 11 -o out/r%d.png
# shellcheck disable=SC2086
case_ "reconstruct a y4m file" "v.y4m" -- "$TOOL" reconstruct s.dat $R --from 10 --to 12 -o out/v.y4m
# shellcheck disable=SC2086
case_ "reconstruct a y4m to stdout" "stdout" -- "$TOOL" reconstruct s.dat $R --from 10 --to 12 -o -
case_ "simulate with ground truth" "s.dat g2.png g5.png" -- \
    "$TOOL" simulate img.pgm --frames 8 --seed 1 -o out/s.dat --gt-at 2,5 --gt-prefix out/g
case_ "flow with a picture" "f.flo f.png" -- "$TOOL" flow img.pgm b8.pgm -o out/f.flo --vis out/f.png

# a later rename failing (the outputs are renamed in the order they were
# opened: s.dat, g2.png, g5.png): the one renamed before it stays (it is
# complete), the rest are as they were
rm -rf out/* ref/*
SPKR_TEST_IO= "$TOOL" simulate img.pgm --frames 8 --seed 1 -o ref/s.dat 2>/dev/null
prepare 0 s.dat g2.png g5.png
SPKR_TEST_IO=rename=2 "$TOOL" simulate img.pgm --frames 8 --seed 1 -o out/s.dat --gt-at 2,5 --gt-prefix out/g 2>err; st=$?
[ $st -eq 2 ] && cmp -s out/s.dat ref/s.dat && unchanged 0 g2.png g5.png && [ -z "$(temps)" ] &&
    grep -q "^spikerecon: out/g2.png: cannot write: Input/output error (renaming" err && ok || bad "rename=2: status $st: $(cat err)"

# demo: 110 kB, so at the edges of the 64 KiB buffer and of pages only
SPKR_TEST_IO= "$TOOL" demo -o ref/demo.png >/dev/null 2>err || bad "demo: $(cat err)"
size=$(wc -c < ref/demo.png | tr -d ' ')
for n in 0 1 4095 4096 65535 65536 65537 $((size - 1)); do
    prepare $n demo.png
    SPKR_TEST_IO=write=$n "$TOOL" demo -o out/demo.png >/dev/null 2>err; st=$?
    [ $st -eq 2 ] && one_message "No space left on device" demo.png && unchanged $n demo.png && [ -z "$(temps)" ] && ok ||
        bad "demo failing at byte $n of $size: status $st: $(cat err)"
done

# a temporary's name already taken by a link to a file of someone else's: not
# followed, the next name is used, the file is left alone
echo "not yours" > victim
ln -s "$T/victim" out/.spikerecon-0000000000001111.tmp
# shellcheck disable=SC2086
SPKR_TEST_IO=ids "$TOOL" reconstruct s.dat $R --at 10 -o out/a.png 2>err
# shellcheck disable=SC2086
SPKR_TEST_IO= "$TOOL" reconstruct s.dat $R --at 10 -o ref/a.png 2>/dev/null
[ "$(cat victim)" = "not yours" ] && [ -L out/.spikerecon-0000000000001111.tmp ] && cmp -s out/a.png ref/a.png &&
    [ ! -e out/.spikerecon-0000000000002222.tmp ] && ok || bad "a link at the temporary's name was followed or the output is wrong: $(cat err)"

echo "write-fail: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
