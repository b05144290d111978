#!/bin/sh
# doc_code_test.sh [MARKDOWN...] - every ```c block of the README (or of the
# files given) is a translation unit that compiles with -Wall -Wextra
# -pedantic -Werror as C99 and C11 (gcc, clang) and as C++11 (g++, clang++):
# the zero-initialisation idiom the docs show (SPKR_ZERO_INIT) included.
# Compilers not installed are skipped, but each language needs one.
# First a self-check: `spkr_decode_desc dd = {0};` as C++ must fail with these
# flags (so the flags do catch the problem the idiom avoids).
cd "$(dirname "$0")/.." || exit 1
[ $# -gt 0 ] || set -- README.md
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
FLAGS="-Wall -Wextra -pedantic -Werror -I."
pass=0; fail=0
have() { command -v "$1" >/dev/null 2>&1; }

blocks=0
for md in "$@"; do
    # block k of FILE.md goes to $T/<name>_k.c
    base=$(basename "$md" .md)
    n=$(awk -v out="$T/$base" '
        /^```c[ \t]*$/ { k++; f = out "_" k ".c"; inb = 1; printf "" > f; next }
        /^```/ && inb   { inb = 0; close(f); next }
        inb             { print > f }
        END             { print k + 0 }' "$md")
    [ "$n" -gt 0 ] || { echo "FAIL: $md has no \`\`\`c block"; fail=$((fail+1)); }
    blocks=$((blocks + n))
done

c_compilers=""; cxx_compilers=""
for c in gcc clang; do if have $c; then c_compilers="$c_compilers $c"; else echo "doc_code_test: $c not installed, skipped"; fi; done
for c in g++ clang++; do if have $c; then cxx_compilers="$cxx_compilers $c"; else echo "doc_code_test: $c not installed, skipped"; fi; done
[ -n "$c_compilers" ] || { echo "FAIL: no C compiler (gcc or clang)"; exit 1; }
[ -n "$cxx_compilers" ] || { echo "FAIL: no C++ compiler (g++ or clang++)"; exit 1; }

# the self-check: {0} as C++ is refused by these flags, SPKR_ZERO_INIT is not
printf '#include "spikerecon.h"\nint f(void);\nint f(void) { spkr_decode_desc dd = {0}; return dd.max_frames; }\n' > "$T/self_zero.c"
printf '#include "spikerecon.h"\nint f(void);\nint f(void) { spkr_decode_desc dd = SPKR_ZERO_INIT; return dd.max_frames; }\n' > "$T/self_macro.c"
for cxx in $cxx_compilers; do
    if $cxx -x c++ -std=c++11 $FLAGS -c "$T/self_zero.c" -o "$T/o.o" 2>/dev/null; then
        echo "FAIL: self-check: {0} compiled as C++ with $cxx (the flags would not catch it)"; fail=$((fail+1))
    else pass=$((pass+1)); fi
    if $cxx -x c++ -std=c++11 $FLAGS -c "$T/self_macro.c" -o "$T/o.o"; then pass=$((pass+1))
    else echo "FAIL: SPKR_ZERO_INIT as C++ with $cxx"; fail=$((fail+1)); fi
done

for src in "$T"/*_[0-9]*.c; do
    [ -f "$src" ] || continue
    for cc in $c_compilers; do
        for std in c99 c11; do
            if $cc -x c -std=$std $FLAGS -c "$src" -o "$T/o.o" 2>"$T/err"; then pass=$((pass+1))
            else fail=$((fail+1)); echo "FAIL: $(basename "$src") as $std with $cc:"; cat "$T/err"; fi
        done
    done
    for cxx in $cxx_compilers; do
        if $cxx -x c++ -std=c++11 $FLAGS -c "$src" -o "$T/o.o" 2>"$T/err"; then pass=$((pass+1))
        else fail=$((fail+1)); echo "FAIL: $(basename "$src") as C++11 with $cxx:"; cat "$T/err"; fi
    done
done
echo "doc_code_test: $blocks code blocks of $*; $pass passed, $fail failed"
[ "$fail" -eq 0 ]
