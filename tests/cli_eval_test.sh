#!/bin/sh
# cli_eval_test.sh TOOL - `spikerecon eval` over a simulated data set in the
# REDS-based layout: the same table and CSV (times aside) with -j 1 and -j 3,
# split into shards and merged, through a list file, GNU parallel (when
# installed) and the Slurm array script run locally; the figures match
# `reconstruct --gt`; a config.yaml beside a file sets its size; the frame
# size guess and warning on simulated files of other sizes.
TOOL=${1:-build/spikerecon}
HERE=$(dirname "$0")
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/cli_common.sh"
no_times() { cut -d, -f1-5,7- "$1"; } # a CSV without its seconds column

# the data set: spike/sceneN_key_id20.dat and gt/sceneN_key_id20.png, 96x64, 40 polls
"$TOOL" demo -o "$T/demo.png" >/dev/null 2>&1 || { echo "FAIL: demo"; exit 1; }
mkdir -p "$T/ds/spike" "$T/ds/gt"
n=0
for v in "0.3 1" "0.5 2" "-0.4 3" "0.8 4" "0.2 5"; do
    set -- $v
    n=$((n+1))
    "$TOOL" simulate "$T/demo.png" -W 96 -H 64 --frames 40 --vx "$1" --seed "$2" -o "$T/ds/spike/scene${n}_key_id20.dat" \
        --gt-at 20 --gt-prefix "$T/g${n}_" >/dev/null 2>&1 || { echo "FAIL: simulate"; exit 1; }
    mv "$T/g${n}_20.png" "$T/ds/gt/scene${n}_key_id20.png"
done
M="--methods tfp,tfi,mahtf:fast -W 96 -H 64"

expect 0 "5 files, 3 configurations" -- "$TOOL" eval "$T/ds" $M -j 1 --no-times --csv "$T/j1.csv"
cp "$T/out" "$T/t1"
check "eval: a row per file" test "$(grep -c '^scene[1-5]_key_id20 ' "$T/t1")" -eq 5
check "eval: progress lines on stderr (not a terminal), the last at 100%" grep -qF "eval: 15 / 15 runs (100%)" "$T/err"
check "eval: a CSV row per file and method" test "$(wc -l < "$T/j1.csv")" -eq 16
expect 0 "" -- "$TOOL" eval "$T/ds" $M -j 3 --no-times --csv "$T/j3.csv"
check "eval -j 3: the same table as -j 1" same "$T/out" "$T/t1"
no_times "$T/j1.csv" > "$T/c1"; no_times "$T/j3.csv" > "$T/c3"
check "eval -j 3: the same CSV as -j 1 (times aside)" same "$T/c1" "$T/c3"
expect 0 "" -- "$TOOL" eval "$T/ds" $M --no-times
check "eval, default -j: the same table" same "$T/out" "$T/t1"

# the figures are those of reconstruct --gt
for f in 1 4; do
    for m in "tfp" "tfi" "mahtf --preset fast"; do
        label=$(echo "$m" | sed 's/ --preset /:/')
        want=$("$TOOL" reconstruct "$T/ds/spike/scene${f}_key_id20.dat" -W 96 -H 64 --method $m --at 20 -o "$T/r.png" \
               --gt "$T/ds/gt/scene${f}_key_id20.png" 2>/dev/null | sed -n 's/.*PSNR \([0-9.]*\) dB, SSIM \([0-9.]*\).*/\1 \2/p')
        got=$(awk -F, -v n="\"scene${f}_key_id20\"" -v c="\"$label\"" '$1 == n && $3 == c { printf "%.2f %.4f", $4, $5 }' "$T/j1.csv")
        check "eval = reconstruct --gt: scene$f $label ('$got' vs '$want')" test -n "$want" -a "$got" = "$want"
    done
done

# split runs merged: the same table
expect 0 "" -- "$TOOL" eval "$T/ds" $M --shard 0/2 --csv "$T/a.csv"
expect 0 "" -- "$TOOL" eval "$T/ds" $M --shard 1/2 --csv "$T/b.csv"
check "shards: 3 and 2 files" test "$(wc -l < "$T/a.csv")" -eq 10 -a "$(wc -l < "$T/b.csv")" -eq 7
expect 0 "5 files, 3 configurations" -- "$TOOL" eval --merge "$T/b.csv" "$T/a.csv" --no-times --csv "$T/ab.csv"
check "merge: the table of one eval over the same files" same "$T/out" "$T/t1"
check "merge: a CSV of every row" test "$(wc -l < "$T/ab.csv")" -eq 16
expect 2 "is given twice" -- "$TOOL" eval --merge "$T/a.csv" "$T/a.csv"
expect 2 "not a CSV of \`spikerecon eval\`" -- "$TOOL" eval --merge "$T/demo.png"

# a list file (paths relative to it), and one .dat file with its truth in ../gt
{ echo "# spike truth poll"; for i in 5 4 3 2 1; do echo "spike/scene${i}_key_id20.dat gt/scene${i}_key_id20.png 20"; done; } > "$T/ds/list.txt"
expect 0 "" -- "$TOOL" eval "$T/ds/list.txt" $M --no-times
check "list file: the same table" same "$T/out" "$T/t1"
expect 0 "1 files, 3 configurations" -- "$TOOL" eval "$T/ds/spike/scene2_key_id20.dat" $M --no-times
check "one file: its row of the table" test "$(grep '^scene2_key_id20 ' "$T/out")" = "$(grep '^scene2_key_id20 ' "$T/t1")"

# the scale-out recipes of docs/datasets.md
mkdir -p "$T/slurm"
for k in 0 1 2; do
    SPIKERECON="$TOOL" SLURM_ARRAY_TASK_ID=$k SLURM_ARRAY_TASK_COUNT=3 sh "$HERE/../examples/slurm_eval.sh" "$T/ds" "$T/slurm" \
        $M >/dev/null 2>&1 || { fail=$((fail+1)); echo "FAIL: slurm_eval.sh task $k"; }
done
expect 0 "" -- "$TOOL" eval --merge "$T/slurm"/part_*.csv --no-times
check "Slurm array run locally, merged: the same table" same "$T/out" "$T/t1"
expect 1 "not an array task" -- sh "$HERE/../examples/slurm_eval.sh" "$T/ds" "$T/slurm"
if command -v parallel >/dev/null 2>&1; then
    mkdir -p "$T/par"
    ls "$T"/ds/spike/*.dat | parallel -j 2 "$TOOL" eval {} $M -j 1 --csv "$T/par/{/.}.csv" >/dev/null 2>&1 ||
        { fail=$((fail+1)); echo "FAIL: parallel"; }
    expect 0 "" -- "$TOOL" eval --merge "$T/par"/*.csv --no-times
    check "GNU parallel, one file a job, merged: the same table" same "$T/out" "$T/t1"
else
    echo "cli eval: GNU parallel not installed: its recipe is not tested (Debian package parallel)"
fi

# bad inputs
expect 1 "usage: spikerecon eval" -- "$TOOL" eval
expect 1 "eval: unknown option '--bogus'" -- "$TOOL" eval "$T/ds" --bogus
expect 1 "--method: 'magic' is not one of" -- "$TOOL" eval "$T/ds" --methods tfp,magic
expect 1 "--shard: '2/2' is not K/N" -- "$TOOL" eval "$T/ds" --shard 2/2
mkdir "$T/nogt"; cp "$T/ds/spike/scene1_key_id20.dat" "$T/nogt/"
expect 2 "no ground truth" -- "$TOOL" eval "$T/nogt" -W 96 -H 64
cp "$T/ds/spike/scene1_key_id20.dat" "$T/nogt/unnamed.dat"
expect 2 "does not end in _key_idK" -- "$TOOL" eval "$T/nogt/unnamed.dat"
echo "spike/scene1_key_id20.dat gt/scene1_key_id20.png 40" > "$T/ds/far.txt"
expect 2 "poll 40 is beyond the last poll 39" -- "$TOOL" eval "$T/ds/far.txt" -W 96 -H 64
expect 1 "--csv: " -- "$TOOL" eval "$T/ds" $M --csv "$T/ds/spike/scene1_key_id20.dat"
check "nothing left behind" test -z "$(find "$T" -name '*.tmp')"

# a data set that states its size (SpikeCV config.yaml)
mkdir -p "$T/cv/spike"
printf 'spike_h: 64\nspike_w: 96\n' > "$T/cv/config.yaml"
cp "$T/ds/spike/scene1_key_id20.dat" "$T/cv/spike/"
expect 0 "96 x 64 pixels, 40 frames" -- "$TOOL" info "$T/cv/spike/scene1_key_id20.dat"
check "config.yaml: said where the size came from" grep -qF "size 96x64 from" "$T/err"
expect 0 "400 x 250" -- "$TOOL" info "$T/cv/spike/scene1_key_id20.dat" -W 400 -H 250 --keep-whole-frames
expect 0 "" -- "$TOOL" reconstruct "$T/cv/spike/scene1_key_id20.dat" --method tfp --rate 0.6 --at 20 -o "$T/cv/r.png"
expect 0 "" -- "$TOOL" reconstruct "$T/ds/spike/scene1_key_id20.dat" -W 96 -H 64 --method tfp --rate 0.6 --at 20 -o "$T/cv/r2.png"
check "reconstruct: the size of config.yaml" same "$T/cv/r.png" "$T/cv/r2.png"
printf 'spike_h: 64\nspike_w: wide\n' > "$T/cv/config.yaml"
expect 2 "spike_w / spike_h do not state a frame size" -- "$TOOL" info "$T/cv/spike/scene1_key_id20.dat"

# the frame size found from the bytes: simulated files of several sizes, some padded
for wh in "160 120" "250 250" "248 250" "120 200"; do
    set -- $wh
    "$TOOL" simulate "$T/demo.png" -W "$1" -H "$2" --frames 130 --vx 0.3 --photons 20 --seed 9 -o "$T/g.dat" >/dev/null 2>&1
    expect 0 "" -- "$TOOL" info --guess-size "$T/g.dat"
    check "guess-size: ${1}x${2} first" test "$(awk '$1 == 1 { print $2 }' "$T/out")" = "${1}x${2}"
    expect 0 "" -- "$TOOL" info "$T/g.dat" -W "$1" -H "$2"
    check "no warning at the right size ${1}x${2}" test -z "$(grep warning "$T/err")"
done
# 248x250 frames read as 400x250 (the byte count divides, 62 frames... of garbage)
"$TOOL" simulate "$T/demo.png" -W 248 -H 250 --frames 200 --vx 0.3 --photons 20 --seed 9 -o "$T/w.dat" >/dev/null 2>&1
expect 0 "warning: $T/w.dat: 400x250 looks implausible" -- "$TOOL" info "$T/w.dat"
check "the warning names the size" grep -qF "try -W 248 -H 250" "$T/err"

echo "cli eval: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
