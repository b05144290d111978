#!/bin/sh
# eval_jobs.sh TOOL DIR [METHODS] - `spikerecon eval -j 2` against `-j 1` over 8
# simulated 400x250 files (121 polls each, at poll 60; METHODS is eval's
# --methods list, default: MAHTF balanced): the
# wall time of each, median of 3 runs, and their ratio. As a control, what
# the machine allows: two independent `-j 1` runs over half the files each
# at once (`--shard 0/2`, `1/2`), against one `-j 1` run over all of them.
# Takes /tmp/bench.lock while timing (and waits while another run holds it).
# docs/datasets.md.
TOOL=${1:-build/spikerecon}
DIR=${2:-build/bench-eval}
METHODS=${3:-}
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
for j in 1 2 c; do
    r=1
    while [ $r -le 3 ]; do
        t0=$(now)
        if [ $j = c ]; then # the control: two independent processes at once
            "$TOOL" eval "$DIR/ds" --rate 0.6 ${METHODS:+--methods "$METHODS"} -j 1 --shard 0/2 --no-times > /dev/null 2>&1 &
            "$TOOL" eval "$DIR/ds" --rate 0.6 ${METHODS:+--methods "$METHODS"} -j 1 --shard 1/2 --no-times > /dev/null 2>&1
            wait
        else
            "$TOOL" eval "$DIR/ds" --rate 0.6 ${METHODS:+--methods "$METHODS"} -j $j --no-times > "$DIR/table_j$j.txt" 2>/dev/null
        fi
        t1=$(now)
        echo "$t0 $t1" | awk '{ printf "%.3f\n", $2 - $1 }' >> "$DIR/times_j$j.txt.new"
        r=$((r + 1))
    done
    sort -n "$DIR/times_j$j.txt.new" > "$DIR/times_j$j.txt"; rm -f "$DIR/times_j$j.txt.new"
done
rm -f /tmp/bench.lock
trap - EXIT INT TERM
m1=$(sed -n 2p "$DIR/times_j1.txt"); m2=$(sed -n 2p "$DIR/times_j2.txt"); mc=$(sed -n 2p "$DIR/times_jc.txt")
cmp -s "$DIR/table_j1.txt" "$DIR/table_j2.txt" && same=identical || same=DIFFERENT
echo "eval, 8 files of 400x250, ${METHODS:-mahtf balanced}: -j 1 $m1 s, -j 2 $m2 s (medians of 3), ratio $(echo "$m1 $m2" | awk '{ printf "%.2f", $2 / $1 }'); tables $same"
echo "control, two independent -j 1 runs on half the files each at once: $mc s, ratio $(echo "$m1 $mc" | awk '{ printf "%.2f", $2 / $1 }') (what the machine allows)"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
