#!/bin/sh
# cli_data_eval_test.sh TOOL DATA - on the shared files: `eval` gives the
# figures of `reconstruct --gt` for every method and preset; the frame size
# guess puts the real capture's 248x250 first; `info` warns on the real
# capture read as 400x250 and on none of the correctly sized files.
TOOL=${1:-build/spikerecon}
DATA=${2:-../shared/data}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
check() { d=$1; shift; if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $d"; fi; }
REAL=$DATA/real/uhsr_helicopter_248x250_200f.dat

# the size of the data
"$TOOL" info "$REAL" >/dev/null 2>"$T/err"
check "info warns on the real capture read as 400x250" grep -qF "400x250 looks implausible" "$T/err"
check "and names 248x250" grep -qF "try -W 248 -H 250" "$T/err"
"$TOOL" info "$REAL" -W 248 >/dev/null 2>"$T/err"
check "no warning on the real capture at 248x250" test -z "$(grep warning "$T/err")"
for f in "$DATA"/reds/*.dat "$DATA"/reds/short41/*.dat; do
    "$TOOL" info "$f" >/dev/null 2>"$T/err"
    check "no warning on $f" test -z "$(grep warning "$T/err")"
    check "guess-size: 400x250 first for $f" test "$("$TOOL" info --guess-size "$f" | awk '$1 == 1 { print $2 }')" = 400x250
done
check "guess-size: 248x250 first for the real capture" test "$("$TOOL" info --guess-size "$REAL" | awk '$1 == 1 { print $2 }')" = 248x250

# eval reproduces reconstruct --gt, every method (automatic exposure, as reconstruct does by default)
"$TOOL" eval "$DATA/reds" "$DATA/reds/short41" --methods tfi,tfp,stf,ltf,mahtf:fast,mahtf:balanced,mahtf:quality \
    --csv "$T/e.csv" > "$T/table" 2>"$T/err" || { fail=$((fail+1)); echo "FAIL: eval"; cat "$T/err"; }
for f in "$DATA"/reds/*.dat "$DATA"/reds/short41/*.dat; do
    name=$(basename "$f" .dat)
    poll=${name##*_key_id}
    truth=${f%.dat}.png
    [ -f "$truth" ] || truth=$(dirname "$f")/${name%_key_id*}_gt_frame$poll.png
    for m in tfi tfp stf ltf "mahtf --preset fast" "mahtf --preset balanced" "mahtf --preset quality"; do
        label=$(echo "$m" | sed 's/ --preset /:/')
        want=$("$TOOL" reconstruct "$f" --method $m --at "$poll" -o "$T/r.png" --gt "$truth" 2>/dev/null |
               sed -n 's/.*PSNR \([0-9.]*\) dB, SSIM \([0-9.]*\).*/\1 \2/p')
        got=$(awk -F, -v n="\"$name\"" -v c="\"$label\"" '$1 == n && $3 == c { printf "%.2f %.4f", $4, $5 }' "$T/e.csv")
        check "eval = reconstruct --gt: $name $label ('$got' vs '$want')" test -n "$want" -a "$got" = "$want"
    done
done
echo "cli-data eval: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
