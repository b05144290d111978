#!/bin/sh
# install_test.sh - `make install` into a temporary DESTDIR puts exactly the
# header, spikerecon.pc, the tool and its man page there; a program outside
# the source tree, built only with `pkg-config --cflags --libs spikerecon`
# against the installed copy, compiles (-Wall -Wextra -Werror) and runs as C
# (gcc, clang) and as C++ (g++, clang++), with worker threads; the man page
# formats without warnings and names every command and option of the tool;
# `make uninstall` removes every file install put. Compilers not installed
# are skipped (each language needs one); pkg-config is required.
cd "$(dirname "$0")/.." || exit 1
. tests/cli_common.sh # usage_options (its counters are reset below)
MAKE=${MAKE:-make}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
ROOT=$T/root
PREFIX=/opt/spikerecon-test
pass=0; fail=0
ok() { pass=$((pass+1)); }
bad() { fail=$((fail+1)); echo "FAIL: $*"; }
have() { command -v "$1" >/dev/null 2>&1; }
have pkg-config || { echo "FAIL: pkg-config is not installed (Debian: apt-get install pkg-config)"; exit 1; }

if $MAKE -s --no-print-directory install PREFIX=$PREFIX DESTDIR="$ROOT" >"$T/log" 2>&1; then ok
else bad "make install:"; cat "$T/log"; exit 1; fi
(cd "$ROOT" && find . -type f | sort) >"$T/files"
printf '%s\n' ./opt/spikerecon-test/bin/spikerecon ./opt/spikerecon-test/include/spikerecon.h \
    ./opt/spikerecon-test/share/man/man1/spikerecon.1 ./opt/spikerecon-test/share/pkgconfig/spikerecon.pc >"$T/want"
if cmp -s "$T/files" "$T/want"; then ok; else bad "installed files:"; diff "$T/want" "$T/files"; fi
cmp -s spikerecon.h "$ROOT$PREFIX/include/spikerecon.h" && ok || bad "installed header differs from spikerecon.h"
[ -x "$ROOT$PREFIX/bin/spikerecon" ] && ok || bad "installed tool is not executable"
"$ROOT$PREFIX/bin/spikerecon" --version >"$T/v" 2>&1 && grep -q "^spikerecon $(sed -n 's/^#define SPKR_VERSION_STRING "\(.*\)"$/\1/p' spikerecon.h)$" "$T/v" \
    && ok || bad "installed tool --version: $(cat "$T/v")"

# pkg-config of the staged copy: the sysroot prefix points -I into DESTDIR
export PKG_CONFIG_PATH="$ROOT$PREFIX/share/pkgconfig" PKG_CONFIG_SYSROOT_DIR="$ROOT"
flags=$(pkg-config --cflags --libs spikerecon) || { bad "pkg-config --cflags --libs spikerecon failed"; flags=; }
for f in "-I$ROOT$PREFIX/include" -lm -pthread; do
    case " $flags " in *" $f "*) ok ;; *) bad "pkg-config flags '$flags' lack $f" ;; esac
done
[ "$(pkg-config --modversion spikerecon)" = "$(sed -n 's/^#define SPKR_VERSION_STRING "\(.*\)"$/\1/p' spikerecon.h)" ] && ok \
    || bad "pkg-config --modversion: $(pkg-config --modversion spikerecon)"

# an outside program: simulate a moving scene, reconstruct a poll with TFP
# and MAHTF on two workers, check it against the ground truth
mkdir "$T/app"
cat >"$T/app/app.c" <<'PROG'
#define SPIKERECON_IMPLEMENTATION
#include <spikerecon.h>
#include <stdio.h>
#include <stdlib.h>

int main(void) {
    enum { W = 64, H = 48, POLLS = 90, KEY = 45 };
    static float scene[W * H], gt[W * H], rate[W * H], gray[W * H];
    spkr_sim_desc sd = SPKR_ZERO_INIT;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    spkr_image im;
    spkr_stream s;
    spkr_sim sim;
    double psnr;
    size_t k;
    spkr_sim_test_scene(W, H, scene);
    im.width = W; im.height = H; im.pixels = scene;
    sd.images = &im; sd.image_count = 1; sd.motion.vx = 0.2; sd.seed = 5;
    if (spkr_simulate(&sd, POLLS, &s) != SPKR_OK) return 2;
    if (spkr_sim_init(&sim, &sd) != SPKR_OK || spkr_sim_ground_truth(&sim, KEY, gt) != SPKR_OK) return 2;
    spkr_sim_free(&sim);
    rd.white_rate = 0.6f;   /* the simulator's default rate of white */
    rd.workers = 2;         /* worker threads: -pthread must be there */
    if (spkr_reconstruct(&s, KEY, &rd, rate) != SPKR_OK) return 2;
    for (k = 0; k < (size_t)W * H; k++) gray[k] = 255.0f * rate[k] / 0.6f;
    psnr = spkr_psnr(gray, gt, (size_t)W * H);
    spkr_stream_free(&s);
    printf("spikerecon %s: MAHTF PSNR %.2f dB\n", spkr_version(), psnr);
    return psnr > 20.0 ? 0 : 1; /* measured: 22.04 dB (the simulation is the same bits everywhere) */
}
PROG
cp "$T/app/app.c" "$T/app/app.cpp"
cd "$T/app" || exit 1
built=0
for cc in gcc clang g++ clang++; do
    have $cc || { echo "install_test: $cc not installed, skipped"; continue; }
    case $cc in *++) src=app.cpp ;; *) src=app.c ;; esac
    # shellcheck disable=SC2086
    if $cc -Wall -Wextra -Werror $src -o app_$cc $flags 2>"$T/err"; then
        if ./app_$cc >"$T/run" 2>&1; then ok; built=$((built+1)); echo "install_test: $cc: $(cat "$T/run")"
        else bad "$cc: the program failed: $(cat "$T/run")"; fi
    else bad "$cc $src \$(pkg-config --cflags --libs spikerecon):"; cat "$T/err"; fi
done
[ "$built" -ge 2 ] && ok || bad "fewer than two compilers built the program"
cd - >/dev/null || exit 1

# the man page: formats cleanly, and names every command and option the tool parses
MAN=$ROOT$PREFIX/share/man/man1/spikerecon.1
if have groff; then
    groff -man -ww -z "$MAN" 2>"$T/err" && [ ! -s "$T/err" ] && ok || { bad "groff warnings:"; cat "$T/err"; }
else echo "install_test: groff not installed, man page formatting not checked"; fi
# every command the installed tool lists, and every option its usage (CMD --help, printed from the
# table the command parses with) names
TOOL_INSTALLED=$ROOT$PREFIX/bin/spikerecon
commands=$("$TOOL_INSTALLED" help | sed -n 's/^  spikerecon \([a-z]*\).*/\1/p' | sort -u)
[ -n "$commands" ] && ok || bad "spikerecon help lists no command"
: >"$T/tool_options"
for c in $commands; do
    grep -q "^\.B $c\b\|^\.B spikerecon $c\b" "$MAN" && ok || bad "man page: no section for command '$c'"
    "$TOOL_INSTALLED" "$c" --help >"$T/help" 2>&1 && ok || bad "$c --help failed"
    usage_options "$T/help" >>"$T/tool_options"
done
sort -u -o "$T/tool_options" "$T/tool_options"
# the options of the man page, unescaped (\-\-gt\-at is --gt-at), one a line
grep -o '\\-[-a-zA-Z0-9\\]*' "$MAN" | sed 's/\\-/-/g' | sed 's/\\$//' | sort -u >"$T/man_options"
for o in $(cat "$T/tool_options"); do
    grep -qxF -- "$o" "$T/man_options" && ok || bad "man page: option $o is not described"
done
# and the other way: no option the tool does not have (but those of pkg-config, ffmpeg and the linker);
# a build without hidapi has no camera command, whose options the page describes too
case " $(echo $commands) " in
*" camera "*)
    for o in $(cat "$T/man_options"); do
        case " - --cflags --libs -i -lm -pthread " in *" $o "*) continue ;; esac
        grep -qxF -- "$o" "$T/tool_options" && ok || bad "man page: option $o is not an option of the tool"
    done ;;
*) echo "install_test: the tool has no camera command (no hidapi): man page options not checked against the tool's" ;;
esac

if $MAKE -s --no-print-directory uninstall PREFIX=$PREFIX DESTDIR="$ROOT" >"$T/log" 2>&1; then ok
else bad "make uninstall:"; cat "$T/log"; fi
left=$(cd "$ROOT" && find . -type f)
[ -z "$left" ] && ok || bad "make uninstall left: $left"
echo "install_test: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
