#!/bin/sh
# mutants.sh [LIST] [DATA] - mutation run (make mutants): every mutant of LIST
# (tests/mutants.txt) is applied alone to a copy of the tree, then the test
# suite runs on it; a mutant is caught when the suite fails. Prints one line
# per mutant and the survivors at the end; exits 1 when any survived (or a
# mutant no longer applies: its text must occur exactly once in its file).
#
# LIST lines: ID|FILE|TEXT|REPLACEMENT|WHAT   (# starts a comment line)
#   TEXT and REPLACEMENT are literal (no regular expression), on one line of
#   FILE. The suite is `make test`, then `make test-data` when DATA (default
#   ../shared/data) exists. A mutant that runs longer than MUTANT_TIMEOUT
#   seconds (default 900) counts as caught.
set -u
LIST=${1:-tests/mutants.txt}
DATA=${2:-../shared/data}
TIMEOUT=${MUTANT_TIMEOUT:-900}
ROOT=$(pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
[ -f "$LIST" ] || { echo "mutants.sh: $LIST not found" >&2; exit 1; }
case "$DATA" in /*) ;; *) DATA="$ROOT/$DATA";; esac

# the suite on a copy of the tree; exit 0 passes, 1 fails, 3 does not build, 124 timed out
suite() {
    (cd "$WORK/tree" && mkdir -p build && timeout "$TIMEOUT" sh -c '
        make --no-print-directory build/test_runner build/spikerecon build/minimal >/dev/null 2>&1 || exit 3
        make --no-print-directory test >/dev/null 2>&1 || exit 1
        if [ -d "$0/reds" ]; then make --no-print-directory test-data DATA="$0" >/dev/null 2>&1 || exit 1; fi
        exit 0' "$DATA")
}
copy_tree() {
    rm -rf "$WORK/tree"
    mkdir -p "$WORK/tree"
    (cd "$ROOT" && tar cf - --exclude=./build --exclude=./.git .) | (cd "$WORK/tree" && tar xf -)
}

# the unmutated tree first: a suite that fails without a mutant would "catch" them all
copy_tree
if ! suite; then echo "mutants.sh: the suite fails on the unmutated tree: fix that first" >&2; exit 1; fi
echo "baseline: the suite passes on the unmutated tree"

caught=0; survived=0; broken=0; survivors=""
while IFS= read -r line; do
    case "$line" in ''|'#'*) continue;; esac
    id=$(printf '%s' "$line" | cut -d'|' -f1)
    file=$(printf '%s' "$line" | cut -d'|' -f2)
    what=$(printf '%s' "$line" | cut -d'|' -f5-)
    copy_tree
    # apply: the 3rd field must occur exactly once in the file
    if ! awk -v spec="$line" -v out="$WORK/tree/$file.new" '
        BEGIN { n = split(spec, f, "|"); old = f[3]; new = f[4]; hits = 0 }
        { s = $0; i = index(s, old)
          if (i > 0) { hits++; s = substr(s, 1, i - 1) new substr(s, i + length(old)) }
          print s > out }
        END { exit hits == 1 ? 0 : 1 }' "$WORK/tree/$file"; then
        printf '%-6s NOT APPLIED (the text is not found exactly once in %s): %s\n' "$id" "$file" "$what"
        broken=$((broken + 1))
        continue
    fi
    mv "$WORK/tree/$file.new" "$WORK/tree/$file"
    start=$(date +%s)
    suite
    status=$?
    secs=$(( $(date +%s) - start ))
    if [ "$status" -eq 0 ]; then
        printf '%-6s SURVIVED (%3d s) %s\n' "$id" "$secs" "$what"
        survived=$((survived + 1)); survivors="$survivors $id"
    else
        case $status in 3) how="does not build";; 124) how="timed out";; *) how="tests fail";; esac
        printf '%-6s caught   (%3d s, %s) %s\n' "$id" "$secs" "$how" "$what"
        caught=$((caught + 1))
    fi
done < "$LIST"
echo "mutants: $caught caught, $survived survived, $broken not applied${survivors:+; survivors:$survivors}"
[ "$survived" -eq 0 ] && [ "$broken" -eq 0 ]
