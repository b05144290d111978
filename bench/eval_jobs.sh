#!/bin/sh
# eval_jobs.sh TOOL DIR [METHODS] - `spikerecon eval -j 2` against `-j 1` over 8
# simulated 400x250 files (121 polls each, at poll 60; METHODS is eval's
# --methods list, default: MAHTF balanced). As a control, what the machine
# allows: two independent `-j 1` runs over half the files each at once
# (`--shard 0/2`, `1/2`). Timing is paired: each of EVAL_ROUNDS rounds (7)
# runs -j 1, -j 2 and the control back to back, so a change in the shared
# machine's speed between rounds touches all three alike; the figure is the
# median over the rounds of each round's ratio (and the median times).
# Takes /tmp/bench.lock while timing (and waits while another run holds it).
# docs/datasets.md.
TOOL=${1:-build/spikerecon}
DIR=${2:-build/bench-eval}
METHODS=${3:-}
ROUNDS=${EVAL_ROUNDS:-7}
set -e
mkdir -p "$DIR/ds/spike" "$DIR/ds/gt"
[ -f "$DIR/demo.png" ] || "$TOOL" demo -o "$DIR/demo.png" >/dev/null 2>&1
i=0
while [ $i -lt 8 ]; do
    f="$DIR/ds/spike/sim${i}_key_id60.dat"
    if [ ! -f "$f" ]; then
        "$TOOL" simulate "$DIR/demo.png" -W 400 -H 250 --frames 121 --vx 0.$((i + 1)) --vy 0.2 --photons 40 --seed $i \
            -o "$f" --gt-at 60 --gt-prefix "$DIR/g$i"_ >/dev/null 2>&1
        mv "$DIR/g${i}_60.png" "$DIR/ds/gt/sim${i}_key_id60.png"
    fi
    i=$((i + 1))
done
while [ -e /tmp/bench.lock ]; do sleep 30; done
touch /tmp/bench.lock
trap 'rm -f /tmp/bench.lock' EXIT INT TERM
now() { date +%s.%N; }
evaluate() { # evaluate JOBS [SHARD]: one eval run, its table kept for -j 1 and -j 2
    "$TOOL" eval "$DIR/ds" --rate 0.6 ${METHODS:+--methods "$METHODS"} -j "$1" ${2:+--shard "$2"} --no-times
}
: > "$DIR/rounds.txt"
r=1
while [ $r -le "$ROUNDS" ]; do
    t0=$(now)
    evaluate 1 > "$DIR/table_j1.txt" 2>/dev/null
    t1=$(now)
    evaluate 2 > "$DIR/table_j2.txt" 2>/dev/null
    t2=$(now)
    evaluate 1 0/2 > /dev/null 2>&1 &
    evaluate 1 1/2 > /dev/null 2>&1
    wait
    t3=$(now)
    cmp -s "$DIR/table_j1.txt" "$DIR/table_j2.txt" || { echo "eval_jobs: the tables of -j 1 and -j 2 differ (round $r)" >&2; exit 1; }
    echo "$t0 $t1 $t2 $t3" | awk '{ a = $2 - $1; b = $3 - $2; c = $4 - $3; printf "%.3f %.3f %.3f %.3f %.3f\n", a, b, c, b / a, c / a }' >> "$DIR/rounds.txt"
    r=$((r + 1))
done
rm -f /tmp/bench.lock
trap - EXIT INT TERM
median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
col() { awk -v c="$1" '{ print $c }' "$DIR/rounds.txt" | median; }
echo "eval, 8 files of 400x250, ${METHODS:-mahtf balanced}, $ROUNDS paired rounds (s: -j 1, -j 2, control; ratios to -j 1):"
awk '{ printf "  round %d: %s s, %s s, %s s; ratios %s, %s\n", NR, $1, $2, $3, $4, $5 }' "$DIR/rounds.txt"
echo "median: -j 1 $(col 1) s, -j 2 $(col 2) s, ratio $(col 4); control $(col 3) s, ratio $(col 5) (what the machine allows); tables identical"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
