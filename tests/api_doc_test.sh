#!/bin/sh
# api_doc_test.sh [HEADER] [API.md] - docs/api.md names every public symbol of
# spikerecon.h, and nothing that is not in it. Public: every spkr_*, SPKR_*
# and SPIKERECON_* identifier of the declaration part of the header (before
# `#endif /* SPIKERECON_H */`), but the internal spkr__ / SPKR__ names, the
# include guards, and wildcards of comments (spkr_*_file, SPKR_MAX_*).
# A name counts as documented when it appears in backquotes: `name` or
# `name(...)`.
cd "$(dirname "$0")/.." || exit 1
HDR=${1:-spikerecon.h}
DOC=${2:-docs/api.md}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
end=$(grep -n '^#endif /\* SPIKERECON_H \*/' "$HDR" | cut -d: -f1)
[ -n "$end" ] || { echo "FAIL: $HDR: no '#endif /* SPIKERECON_H */'"; exit 1; }
names() { grep -ow 'spkr_[A-Za-z0-9_]*\|SPKR_[A-Za-z0-9_]*\|SPKRDEF\|SPIKERECON_[A-Za-z0-9_]*' |
          grep -v '^spkr__\|^SPKR__\|_$\|^SPIKERECON_H$\|^SPIKERECON_IMPLEMENTATION_DONE$' | sort -u; }
head -n "$end" "$HDR" | names >"$T/public"
# backquoted spans of the doc, and every name inside them
grep -o '`[^`]*`' "$DOC" | names >"$T/documented"
grep -ow 'spkr_[A-Za-z0-9_]*\|SPKR_[A-Za-z0-9_]*\|SPIKERECON_[A-Za-z0-9_]*' "$DOC" | grep -v '_$' | sort -u >"$T/mentioned"
names <"$HDR" >"$T/all"   # the whole header: also the implementation's names
fail=0
missing=$(comm -23 "$T/public" "$T/documented")
[ -z "$missing" ] || { echo "FAIL: public symbols of $HDR not in $DOC:"; echo "$missing" | sed 's/^/  /'; fail=1; }
stale=$(comm -23 "$T/mentioned" "$T/all")
[ -z "$stale" ] || { echo "FAIL: $DOC names symbols $HDR does not have:"; echo "$stale" | sed 's/^/  /'; fail=1; }
[ "$(wc -l <"$T/public")" -gt 100 ] || { echo "FAIL: only $(wc -l <"$T/public") public symbols found in $HDR (the extraction broke?)"; fail=1; }
echo "api_doc_test: $(wc -l <"$T/public") public symbols of $HDR, $(comm -12 "$T/public" "$T/documented" | wc -l) documented in $DOC"
exit $fail
