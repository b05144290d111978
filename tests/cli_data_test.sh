#!/bin/sh
# cli_data_test.sh TOOL DATA - `spikerecon reconstruct` on the shared REDS files
# reproduces the TFP figures of DATA/README.md within 0.2 dB.
TOOL=${1:-build/spikerecon}
DATA=${2:-../shared/data}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0; fail=0
# file window README-PSNR
while read -r name window want; do
    out=$("$TOOL" reconstruct "$DATA/reds/${name}_key_id151.dat" --method tfp --window "$window" --rate 0.6 \
          --at 151 -o "$T/r.png" --gt "$DATA/reds/${name}_key_id151.png" 2>/dev/null)
    got=$(echo "$out" | sed -n 's/.*PSNR \([0-9.]*\) dB.*/\1/p')
    if [ -n "$got" ] && awk -v g="$got" -v w="$want" 'BEGIN { d = g - w; exit !(d < 0.2 && d > -0.2) }'; then
        pass=$((pass+1))
    else
        fail=$((fail+1)); echo "FAIL: $name TFP-$window: got '${got}' dB, README $want dB"
    fi
done <<'LIST'
200_part1 13 25.38
200_part1 21 29.05
200_part1 41 31.55
200_part1 81 29.78
200_part3 13 25.23
200_part3 21 28.40
200_part3 41 28.81
200_part3 81 26.27
203_part2 13 24.30
203_part2 21 25.69
203_part2 41 23.47
203_part2 81 20.62
LIST
for extra in tests/cli_data_*_test.sh; do # the parts' own data CLI tests
    [ -f "$extra" ] || continue
    if sh "$extra" "$TOOL" "$DATA"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $extra"; fi
done
echo "cli-data: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
