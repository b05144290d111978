# cli_common.sh - what the CLI test scripts share; sourced with T (a scratch
# directory) set, it defines pass/fail counters and:
#   expect STATUS MESSAGE-SUBSTRING -- command...   (a fixed string; "" = any output)
#   check DESCRIPTION test-expression...
#   same FILE FILE                                  (byte-identical)
#   usage_options FILE   the options a usage (`spikerecon CMD --help`) names, one a line, sorted:
#                        the words starting with - at the start of its option lines ("  -q, --quiet ...")
pass=0; fail=0
expect() {
    want=$1; msg=$2; shift 3
    "$@" >"$T/out" 2>"$T/err"; got=$?
    if [ "$got" -eq "$want" ] && { [ -z "$msg" ] || grep -qF -- "$msg" "$T/err" "$T/out"; }; then pass=$((pass+1))
    else fail=$((fail+1)); echo "FAIL: $* -> status $got (want $want), output:"; cat "$T/err" "$T/out"; fi
}
check() { d=$1; shift; if "$@"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $d"; fi; }
same() { cmp -s "$1" "$2"; }
usage_options() {
    awk '/^  -/ { for (i = 1; i <= NF; i++) { t = $i; sub(/,$/, "", t); if (t ~ /^-/) print t; else break } }' "$1" | sort -u
}
