#!/bin/sh
# cli_flow_test.sh - checks of `spikerecon flow`. Usage: sh tests/cli_flow_test.sh build/spikerecon
# Exit status 0 when every check passes. Uses python3 (standard library only) to make
# the PNG inputs and to read the .flo back.
tool=${1:?usage: cli_flow_test.sh path/to/spikerecon}
dir=$(mktemp -d "${TMPDIR:-/tmp}/cli_flow.XXXXXX") || exit 1
trap 'rm -rf "$dir"' EXIT
fail=0
check() { # check "what" expected_status actual_status
    if [ "$2" != "$3" ]; then echo "FAIL cli flow: $1: exit $3, expected $2"; fail=1; fi
}
# two 48x32 gray PNGs, the second shifted right by 1 px (python3 zlib: no other tool needed)
python3 - "$dir" <<'PY' || { echo "FAIL cli flow: python3 needed to make test images"; exit 1; }
import sys, zlib, struct, math
def png(path, w, h, pix):
    raw = b"".join(b"\0" + bytes(pix[y*w:(y+1)*w]) for y in range(h))
    def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
                           chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
f = lambda x, y: int(128 + 50 * math.sin(0.5 * x + 0.2 * y) + 40 * math.cos(0.3 * y - 0.4 * x))
d = sys.argv[1]
png(d + "/a.png", 48, 32, [f(x, y) for y in range(32) for x in range(48)])
png(d + "/b.png", 48, 32, [f(x - 1, y) for y in range(32) for x in range(48)])
png(d + "/c.png", 20, 10, [f(x, y) for y in range(10) for x in range(20)])
open(d + "/bad.png", "wb").write(b"not a png at all")
PY
"$tool" flow 2>/dev/null; check "no arguments" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" 2>/dev/null; check "no -o" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" -o 2>/dev/null; check "-o without a value" 1 $?
"$tool" flow "$dir/a.png" "$dir/b.png" -o "$dir/x.flo" --frobnicate 2>/dev/null; check "unknown option" 1 $?
"$tool" flow "$dir/a.png" "$dir/missing.png" -o "$dir/x.flo" 2>/dev/null; check "missing image" 2 $?
"$tool" flow "$dir/a.png" "$dir/bad.png" -o "$dir/x.flo" 2>/dev/null; check "unreadable image" 2 $?
"$tool" flow "$dir/a.png" "$dir/c.png" -o "$dir/x.flo" 2>/dev/null; check "size mismatch" 2 $?
[ -e "$dir/x.flo" ] && { echo "FAIL cli flow: output written after a failure"; fail=1; }
msg=$("$tool" flow "$dir/a.png" "$dir/bad.png" -o "$dir/x.flo" 2>&1)
case "$msg" in *bad.png*) ;; *) echo "FAIL cli flow: message does not name the file: $msg"; fail=1 ;; esac
"$tool" flow "$dir/a.png" "$dir/b.png" -o "$dir/x.flo" --vis "$dir/x.png"; check "success" 0 $?
python3 - "$dir/x.flo" <<'PY' || fail=1
import sys, struct
d = open(sys.argv[1], "rb").read()
tag, w, h = struct.unpack("<fii", d[:12])
ok = tag == 202021.25 and (w, h) == (48, 32) and len(d) == 12 + 8 * w * h
u = struct.unpack("<%df" % (2 * w * h), d[12:])[0::2]
mean = sum(u[y * w + x] for y in range(8, 24) for x in range(8, 40)) / (16 * 32)
if not ok or abs(mean - 1.0) > 0.2:
    print("FAIL cli flow: bad .flo (tag %r size %dx%d mean u %.3f)" % (tag, w, h, mean)); sys.exit(1)
PY
[ -s "$dir/x.png" ] || { echo "FAIL cli flow: no --vis picture"; fail=1; }
ls "$dir" | grep -q '\.tmp$' && { echo "FAIL cli flow: temporary file left behind"; fail=1; }
[ $fail = 0 ] && echo "cli flow: all checks passed"
exit $fail
