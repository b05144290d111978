#!/bin/sh
# long_run.sh - the long fuzzing campaign: each harness in turn (never two at
# once), RUNS executions each, niced, one process, one job. Appends one line
# per run to build/fuzz/campaign.log: date, harness, executions, result.
#   sh fuzz/long_run.sh 10500000 decode rowtag push recon
# One plain libFuzzer process (no -jobs: that would fork a child writing
# fuzz-N.log in the current directory; one process is the same load).
# Build first with `make fuzz-build`. Stops at the first finding.
set -u
runs=$1; shift
mkdir -p build/fuzz
for h in "$@"; do
  mkdir -p build/fuzz/corpus-$h
  log=build/fuzz/long-$h-$(date +%H%M%S).log
  len=4096; [ "$h" = recon ] && len=600 # recon inputs are at most 530 bytes
  dict=fuzz/spkr.dict; [ -f "fuzz/$h.dict" ] && dict=fuzz/$h.dict # a harness's own dictionary (image)
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  nice -n 10 build/fuzz/fuzz_$h -runs="$runs" -max_len=$len -dict=$dict \
    -artifact_prefix=build/fuzz/$h- -print_final_stats=1 build/fuzz/corpus-$h fuzz/corpus/$h >"$log" 2>&1
  rc=$?
  execs=$(grep 'stat::number_of_executed_units' "$log" | tail -1 | awk '{print $2}')
  echo "$(date -u +%FT%TZ) $h execs=${execs:-?} rc=$rc sha=$(sha1sum build/fuzz/fuzz_$h | cut -c1-12) log=$log" >> build/fuzz/campaign.log
  [ $rc -eq 0 ] || { echo "$h: finding, see $log"; exit 1; }
done
