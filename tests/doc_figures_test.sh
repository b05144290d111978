#!/bin/sh
# doc_figures_test.sh TOOL DATA - the quality figures the docs quote are what
# the tool gives now (make test-data): every cell of README's "Results" table
# and the PSNR / SSIM columns of docs/mahtf.md's "Measured" table, each
# reproduced with `spikerecon reconstruct FILE --rate 0.6 --at 151 --gt
# TRUTH` and the flags of its row. The reconstruction is the same bits on
# every machine and for any number of workers, so per-file cells must match
# as printed (PSNR to 0.01 dB, SSIM to the digits shown); means, computed
# here from the rounded per-file values, within 0.011 dB / 0.0011. Times are
# not checked (they belong to the benchmarks). A row without a flag of the
# tool (MAHTF, no_refine) is reported as not checked.
TOOL=${1:-build/spikerecon}
DATA=${2:-../shared/data}
cd "$(dirname "$0")/.." || exit 1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
FILES="200_part1 200_part3 203_part2"

# quality FILE FLAGS...: "PSNR SSIM" of poll 151 (cached per file and flags)
quality() {
    f=$1; shift
    key=$(printf '%s_%s' "$f" "$*" | tr -c 'A-Za-z0-9_\n' '_')
    if [ ! -f "$T/$key" ]; then
        # shellcheck disable=SC2068
        "$TOOL" reconstruct "$DATA/reds/${f}_key_id151.dat" $@ --rate 0.6 --at 151 -o "$T/r.png" \
            --gt "$DATA/reds/${f}_key_id151.png" 2>/dev/null |
            sed -n 's/.*PSNR \([0-9.]*\) dB, SSIM \([0-9.]*\).*/\1 \2/p' >"$T/$key"
    fi
    cat "$T/$key"
}
# cell WHAT DOC-PSNR DOC-SSIM(or -) GOT-PSNR GOT-SSIM TOLERANCE-PSNR TOLERANCE-SSIM
cell() {
    if awk -v dp="$2" -v ds="$3" -v gp="$4" -v gs="$5" -v tp="$6" -v ts="$7" 'BEGIN {
            if (gp == "") exit 1
            d = dp - gp; if (d < 0) d = -d; if (d > tp) exit 1
            if (ds != "-") { e = ds - gs; if (e < 0) e = -e; if (e > ts) exit 1 }
            exit 0 }'; then pass=$((pass+1))
    else fail=$((fail+1)); echo "FAIL: $1: the doc says $2${3:+ / $3}, the tool gives ${4:-nothing}${5:+ / $5}"; fi
}
# check_row WHERE LABEL "FLAGS" FILE1-CELL FILE2-CELL FILE3-CELL MEAN-CELL  (a cell: "PSNR" or "PSNR / SSIM")
check_row() {
    where=$1; label=$2; flags=$3; shift 3
    sp=0; ss=0; i=0
    for f in $FILES; do
        i=$((i+1))
        eval "c=\${$i}"
        # shellcheck disable=SC2154
        dp=$(echo "$c" | awk '{ print $1 }'); ds=$(echo "$c" | awk -F' / ' 'NF > 1 { print $2 } NF < 2 { print "-" }')
        # shellcheck disable=SC2086
        q=$(quality "$f" $flags)
        gp=${q% *}; gs=${q#* }
        # SSIM: half a unit of the last digit shown, plus half of the tool's (it prints 4)
        tol=$(awk -v s="$ds" 'BEGIN { n = index(s, "."); d = n ? length(s) - n : 4; print 0.5 * 10 ^ -d + 0.00005 + 1e-9 }')
        cell "$where: $label, $f" "$dp" "$ds" "$gp" "$gs" 0.0001 $tol
        sp=$(awk -v a="$sp" -v b="$gp" 'BEGIN { print a + b }'); ss=$(awk -v a="$ss" -v b="$gs" 'BEGIN { print a + b }')
    done
    eval "c=\${4}"
    dp=$(echo "$c" | awk '{ print $1 }'); ds=$(echo "$c" | awk -F' / ' 'NF > 1 { print $2 } NF < 2 { print "-" }')
    cell "$where: $label, mean" "$dp" "$ds" "$(awk -v a="$sp" 'BEGIN { printf "%.4f", a / 3 }')" \
        "$(awk -v a="$ss" 'BEGIN { printf "%.5f", a / 3 }')" 0.011 0.0011
}

for f in $FILES; do
    [ -f "$DATA/reds/${f}_key_id151.dat" ] || { echo "FAIL: $DATA/reds/${f}_key_id151.dat not found"; exit 1; }
done

# README "Results": | file | best TFP window | fast | balanced | quality |
awk -F' *\\| *' '/^\| 20[03]_part[0-9] \|/ || /^\| mean \|/ { print $2 "|" $3 "|" $4 "|" $5 "|" $6 }' README.md >"$T/readme"
[ "$(wc -l <"$T/readme")" -eq 4 ] || { echo "FAIL: README.md: the Results table has not 4 rows"; fail=$((fail+1)); }
for col in 3 4 5; do
    case $col in 3) flags="--preset fast" ;; 4) flags="" ;; 5) flags="--preset quality" ;; esac
    set -- $(awk -F'|' -v c=$col '{ gsub(/ /, "_", $c); print $c }' "$T/readme")
    a=$(echo "$1" | tr _ ' '); b=$(echo "$2" | tr _ ' '); c3=$(echo "$3" | tr _ ' '); m=$(echo "$4" | tr _ ' ')
    check_row "README Results" "${flags:-balanced}" "$flags" "$a" "$b" "$c3" "$m"
done
# the best TFP window: "31.53 (41 polls)"
tsum=0
while IFS='|' read -r f tfp rest; do
    [ "$f" = mean ] && { cell "README Results: TFP, mean" "$tfp" - "$(awk -v a="$tsum" 'BEGIN { printf "%.4f", a / 3 }')" "" 0.011 0; continue; }
    p=${tfp%% *}; w=$(echo "$tfp" | sed -n 's/.*(\([0-9]*\) polls).*/\1/p')
    q=$(quality "$f" --method tfp --window "$w")
    cell "README Results: TFP-$w, $f" "$p" - "${q% *}" "" 0.0001 0
    tsum=$(awk -v a="$tsum" -v b="${q% *}" 'BEGIN { print a + b }')
done <"$T/readme"

# docs/mahtf.md "Measured": | method | 200_part1 | 200_part3 | 203_part2 | mean PSNR / SSIM | ms/frame |
awk -F' *\\| *' '/^\| method \| 200_part1/ { on = 1; next } on && /^\|---/ { next } on && /^\|/ { print $2 "|" $3 "|" $4 "|" $5 "|" $6; next } on { exit }' \
    docs/mahtf.md | tr -d '*' >"$T/mahtf"
[ "$(wc -l <"$T/mahtf")" -ge 5 ] || { echo "FAIL: docs/mahtf.md: no Measured table found"; fail=$((fail+1)); }
while IFS='|' read -r label a b c m; do
    case $label in
        TFP-41) flags="--method tfp --window 41" ;;
        TFI) flags="--method tfi" ;;
        "STF only") flags="--method stf" ;;
        "LTF only") flags="--method ltf" ;;
        "MAHTF (default)") flags="" ;;
        "MAHTF, force_full") flags="--no-shortcuts" ;;
        "MAHTF, spike prelim") flags="--prelim spikes" ;;
        "MAHTF, window 80") flags="--window 80" ;;
        "MAHTF, preset fast") flags="--preset fast" ;;
        "MAHTF, preset quality") flags="--preset quality" ;;
        *) echo "doc_figures_test: docs/mahtf.md row '$label' not checked (no flag of the tool)"; continue ;;
    esac
    check_row "docs/mahtf.md Measured" "$label" "$flags" "$a" "$b" "$c" "$m"
done <"$T/mahtf"

echo "doc_figures_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
