#!/bin/sh
# cli_options_test.sh TOOL - the options each command's usage lists are
# exactly the options it accepts. For every command `spikerecon help` lists:
# `CMD --help` and `CMD -h` print the same usage on stdout (status 0, stderr
# empty), and a usage error prints that usage too (after "spikerecon: ");
# every option the usage names is accepted (run with a value and then an
# option that does not exist, so that no work is ever done: never "unknown
# option" for it), and every option of the other commands that the usage
# does not name, and a made-up one, is refused as an unknown option with
# status 1; `CMD --version` prints "spikerecon VERSION" (the header's).
TOOL=${1:-build/spikerecon}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/cli_common.sh" # pass, fail; expect, check, same, usage_options
README=$(dirname "$0")/../README.md
HEADER=$(dirname "$0")/../spikerecon.h
version=$(sed -n 's/^#define SPKR_VERSION_STRING "\(.*\)"$/\1/p' "$HEADER")
MADE_UP=--zz-no-such-option


check "--version: spikerecon $version" test "$("$TOOL" --version)" = "spikerecon $version"
commands=$("$TOOL" help | sed -n 's/^  spikerecon \([a-z]*\).*/\1/p' | sort -u)
check "help lists at least the six commands" test "$(echo "$commands" | wc -l)" -ge 6
for c in $commands; do
    "$TOOL" "$c" --help >"$T/$c.help" 2>"$T/err"; st=$?
    check "$c --help: status 0 ($st), stderr empty" test "$st" -eq 0 -a ! -s "$T/err"
    "$TOOL" "$c" -h >"$T/h" 2>&1
    check "$c -h prints what --help does" same "$T/$c.help" "$T/h"
    usage_options "$T/$c.help" >"$T/$c.options"
    check "$c --help names options" test -s "$T/$c.options"
    for o in --help -h --version -q --quiet; do
        check "$c --help names the common option $o" grep -qxF -- "$o" "$T/$c.options"
    done
    "$TOOL" "$c" --version >"$T/v" 2>"$T/err"; st=$?
    check "$c --version: status 0, 'spikerecon $version' on stdout ($(cat "$T/v"))" \
        test "$st" -eq 0 -a "$(cat "$T/v")" = "spikerecon $version" -a ! -s "$T/err"
done
cat "$T"/*.options | sort -u >"$T/all.options"
for c in $commands; do
    while read -r o; do
        case $o in --help|-h|--version) continue ;; esac
        # the option, a value (a word, or an argument for an option without one), then an unknown option
        "$TOOL" "$c" "$o" 1 "$MADE_UP" >"$T/out" 2>"$T/err"; st=$?
        if [ "$st" -eq 1 ] && ! grep -qF -- "unknown option '$o'" "$T/err"; then pass=$((pass+1))
        else fail=$((fail+1)); echo "FAIL: $c $o 1 $MADE_UP -> status $st (want 1), $o must be accepted:"; cat "$T/err"; fi
    done <"$T/$c.options"
    for o in $(comm -23 "$T/all.options" "$T/$c.options") "$MADE_UP"; do
        expect 1 "$c: unknown option '$o'" -- "$TOOL" "$c" "$o" 1
    done
done
# a usage error prints the usage --help prints (reconstruct: a FILE, but neither --at nor a range)
for c in $commands; do
    case $c in
        demo) continue ;;  # runs without arguments
        reconstruct) "$TOOL" "$c" x.dat -o x.png 2>"$T/err" >/dev/null ;;
        *) "$TOOL" "$c" 2>"$T/err" >/dev/null ;;
    esac
    st=$?
    { printf 'spikerecon: '; cat "$T/$c.help"; } >"$T/want"
    check "$c: a usage error (status $st) prints the usage of --help" test "$st" -eq 1
    check "$c: the usage error's text is --help's" same "$T/want" "$T/err"
done
# README shows the overview's forms of every command as `spikerecon help` prints them
"$TOOL" help | grep '^  spikerecon \|^      ' >"$T/forms"
while IFS= read -r line; do
    check "README.md shows the line of spikerecon help:$line" grep -qxF -- "  $line" "$README"
done <"$T/forms"
echo "cli options: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
