#!/bin/sh
# cli_batch_test.sh TOOL - `reconstruct` over several inputs in one call:
# outputs named from a pattern holding the input's name (%n), the same files
# with -j 1, -j 3 and one call per input; a failing input leaves the others.
TOOL=${1:-build/spikerecon}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/cli_common.sh"

"$TOOL" demo -o "$T/demo.png" >/dev/null 2>&1 || { echo "FAIL: demo"; exit 1; }
mkdir -p "$T/in" "$T/one" "$T/j1" "$T/j3" "$T/gt"
for i in 1 2 3; do
    "$TOOL" simulate "$T/demo.png" -W 80 -H 48 --frames 40 --vx 0.$i --seed $i -o "$T/in/clip$i.dat" --gt-at 20 \
        --gt-prefix "$T/g$i"_ >/dev/null 2>&1 || { echo "FAIL: simulate"; exit 1; }
    mv "$T/g${i}_20.png" "$T/gt/clip$i.png"
    "$TOOL" reconstruct "$T/in/clip$i.dat" -W 80 -H 48 --method tfp --rate 0.6 --from 18 --to 22 --step 2 \
        -o "$T/one/clip${i}_%03d.png" >/dev/null 2>&1
done
R="-W 80 -H 48 --method tfp --rate 0.6 --from 18 --to 22 --step 2"
expect 0 "" -- "$TOOL" reconstruct "$T"/in/clip*.dat $R -o "$T/j1/%n_%03d.png" -j 1
expect 0 "" -- "$TOOL" reconstruct "$T"/in/clip*.dat $R -o "$T/j3/%n_%03d.png" -j 3
check "batch: 9 files each" test "$(ls "$T/j1" | wc -l)" -eq 9 -a "$(ls "$T/j3" | wc -l)" -eq 9
ok=1
for f in "$T"/one/*.png; do same "$f" "$T/j1/$(basename "$f")" && same "$f" "$T/j3/$(basename "$f")" || ok=0; done
check "batch -j 1 and -j 3: the files of one call per input" test $ok -eq 1
# --at with a ground truth named from the input
expect 0 "PSNR" -- "$TOOL" reconstruct "$T"/in/clip*.dat -W 80 -H 48 --method tfp --rate 0.6 --at 20 -o "$T/j1/%n.png" \
    --gt "$T/gt/%n.png" -j 2
check "batch --gt %n: a figure per input" test "$(grep -c 'PSNR' "$T/out")" -eq 3
check "batch --at: one file per input" test -s "$T/j1/clip1.png" -a -s "$T/j1/clip2.png" -a -s "$T/j1/clip3.png"
# bad usage, and a failing input
expect 1 "several inputs need %n" -- "$TOOL" reconstruct "$T"/in/clip1.dat "$T"/in/clip2.dat $R -o "$T/x_%03d.png"
mkdir "$T/other"; cp "$T/in/clip1.dat" "$T/other/"
expect 1 "have the same name clip1" -- "$TOOL" reconstruct "$T/in/clip1.dat" "$T/other/clip1.dat" $R -o "$T/x/%n_%03d.png"
expect 1 "'0' is not a whole number" -- "$TOOL" reconstruct "$T"/in/clip*.dat $R -o "$T/x/%n_%03d.png" -j 0
head -c 4800 "$T/in/clip2.dat" > "$T/other/short.dat" # 10 frames: poll 22 is beyond it
mkdir "$T/part"
expect 2 "1 of 3 inputs failed" -- "$TOOL" reconstruct "$T/in/clip1.dat" "$T/other/short.dat" "$T/in/clip3.dat" $R -o "$T/part/%n_%03d.png" -j 2
check "the failing input left nothing, the others their files" test "$(ls "$T/part" | wc -l)" -eq 6 -a ! -e "$T/part/short_018.png"
check "no temporary files" test -z "$(find "$T" -name '*.tmp')"
echo "cli batch: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
