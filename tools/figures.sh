#!/bin/sh
# figures.sh TOOL MONTAGE DATA OUTDIR - the pictures of the docs, made by the
# tool (make figures): every method side by side on poll 151 of a REDS-based
# file with its ground truth (white 0.6; PSNR / SSIM in the labels), and on
# poll 100 of the real capture (248x250, the white rate `spikerecon info`
# estimates for the whole file, the same for every method). Writes
# OUTDIR/methods_reds.png, OUTDIR/methods_real.png and OUTDIR/figures.txt
# (the commands and the figures in the labels).
set -u
TOOL=$1; MONTAGE=$2; DATA=$3; OUT=$4
REDS=$DATA/reds/200_part1_key_id151
REAL=$DATA/real/uhsr_helicopter_248x250_200f.dat
for f in "$REDS.dat" "$REDS.png" "$REAL"; do
    [ -f "$f" ] || { echo "figures: $f not found (DATA=$DATA)"; exit 2; }
done
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# name|label|flags of each method
METHODS="tfi|TFI|--method tfi
tfp|TFP (41 polls)|--method tfp
stf|STF|--method stf
ltf|LTF|--method ltf
fast|MAHTF fast|--preset fast
balanced|MAHTF balanced|
quality|MAHTF quality|--preset quality"
: >"$T/figures.txt"
log() { printf '%s\n' "$*" >>"$T/figures.txt"; }

log "# make figures: $(basename "$REDS").dat, poll 151, white 0.6 (PSNR dB / SSIM against the ground truth)"
set -- "$REDS.png" "ground truth (poll 151)"
while IFS='|' read -r name label flags; do
    # shellcheck disable=SC2086
    cmd="$TOOL reconstruct $REDS.dat $flags --rate 0.6 --at 151 -o $T/reds_$name.png --gt $REDS.png"
    # shellcheck disable=SC2086
    line=$($cmd 2>/dev/null) || { echo "figures: failed: $cmd"; exit 2; }
    q=$(printf '%s\n' "$line" | sed -n 's/.*PSNR \([0-9.]*\) dB, SSIM \([0-9.]*\).*/\1 dB \/ \2/p')
    [ -n "$q" ] || { echo "figures: no PSNR from: $cmd"; exit 2; }
    log "$label: $q    ($(printf '%s' "$cmd" | sed -e "s|$T/|OUT/|" -e "s/  */ /g"))"
    set -- "$@" "$T/reds_$name.png" "$label  $q"
done <<EOM
$METHODS
EOM
"$MONTAGE" "$T/methods_reds.png" 4 "$@" || exit 2

white=$("$TOOL" info "$REAL" -W 248 | sed -n 's/^auto white *\([0-9.]*\) .*/\1/p')
[ -n "$white" ] || { echo "figures: no white rate from spikerecon info $REAL"; exit 2; }
log "# $(basename "$REAL"), -W 248, poll 100, white $white (spikerecon info's estimate for the file)"
set --
while IFS='|' read -r name label flags; do
    cmd="$TOOL reconstruct $REAL -W 248 $flags --rate $white --at 100 -o $T/real_$name.png"
    # shellcheck disable=SC2086
    $cmd >/dev/null 2>&1 || { echo "figures: failed: $cmd"; exit 2; }
    log "$label    ($(printf '%s' "$cmd" | sed -e "s|$T/|OUT/|" -e "s/  */ /g"))"
    set -- "$@" "$T/real_$name.png" "$label"
done <<EOM
$METHODS
EOM
"$MONTAGE" "$T/methods_real.png" 4 "$@" || exit 2

# all made: into place (a failure above leaves the previous pictures)
for f in methods_reds.png methods_real.png figures.txt; do
    cp "$T/$f" "$OUT/$f.tmp" && mv "$OUT/$f.tmp" "$OUT/$f" || { echo "figures: cannot write $OUT/$f"; rm -f "$OUT/$f.tmp"; exit 2; }
done
cat "$OUT/figures.txt"
echo "figures: wrote $OUT/methods_reds.png, $OUT/methods_real.png, $OUT/figures.txt"
