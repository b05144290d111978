#!/bin/sh
# figures.sh TOOL MONTAGE DATA OUTDIR - the pictures of the docs, made by the
# tool (make figures): every method side by side on poll 151 of a REDS-based
# file with its ground truth (white 0.6; PSNR / SSIM in the labels), and on
# poll 100 of the real capture (248x250, the white rate `spikerecon info`
# estimates for the whole file, the same for every method); and the optical
# flow between two MAHTF frames of the REDS-based file (polls 131 and 171) as
# `spikerecon flow --vis` draws it (hue: direction, saturation: speed).
# Writes OUTDIR/methods_reds.png, OUTDIR/methods_real.png, OUTDIR/flow_reds.png
# and OUTDIR/figures.txt (the commands and the figures in the labels).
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

# sheet OUT.png [TILE LABEL] -- ARGS...: every method of $METHODS, as
# `$TOOL reconstruct ARGS FLAGS -o TILE.png` (with --gt among ARGS its PSNR /
# SSIM go into the label), side by side after the optional first tile
sheet() {
    out=$1; shift
    : >"$T/tiles"
    while [ "$1" != -- ]; do printf '%s\n%s\n' "$1" "$2" >>"$T/tiles"; shift 2; done
    shift
    while IFS='|' read -r name label flags; do
        cmd="$TOOL reconstruct $* $flags -o $T/tile_$name.png"
        # shellcheck disable=SC2086
        line=$($cmd 2>/dev/null) || { echo "figures: failed: $cmd"; exit 2; }
        q=$(printf '%s\n' "$line" | sed -n 's/.*PSNR \([0-9.]*\) dB, SSIM \([0-9.]*\).*/\1 dB \/ \2/p')
        case " $* " in *" --gt "*) [ -n "$q" ] || { echo "figures: no PSNR from: $cmd"; exit 2; } ;; esac
        log "$label${q:+: $q}    ($(printf '%s' "$cmd" | sed -e "s|$T/|OUT/|" -e "s/  */ /g"))"
        printf '%s\n%s\n' "$T/tile_$name.png" "$label${q:+  $q}" >>"$T/tiles"
    done <<EOM
$METHODS
EOM
    set --
    while IFS= read -r tile && IFS= read -r label; do set -- "$@" "$tile" "$label"; done <"$T/tiles"
    "$MONTAGE" "$out" 4 "$@" || exit 2
}

log "# make figures: $(basename "$REDS").dat, poll 151, white 0.6 (PSNR dB / SSIM against the ground truth)"
sheet "$T/methods_reds.png" "$REDS.png" "ground truth (poll 151)" -- "$REDS.dat" --rate 0.6 --at 151 --gt "$REDS.png"

white=$("$TOOL" info "$REAL" -W 248 | sed -n 's/^auto white *\([0-9.]*\) .*/\1/p')
[ -n "$white" ] || { echo "figures: no white rate from spikerecon info $REAL"; exit 2; }
log "# $(basename "$REAL"), -W 248, poll 100, white $white (spikerecon info's estimate for the file)"
sheet "$T/methods_real.png" -- "$REAL" -W 248 --rate "$white" --at 100

log "# $(basename "$REDS").dat: the flow from poll 131 to poll 171 (MAHTF frames, white 0.6)"
for p in 131 171; do
    cmd="$TOOL reconstruct $REDS.dat --rate 0.6 --at $p -q -o $T/flow_$p.png"
    $cmd || { echo "figures: failed: $cmd"; exit 2; }
    log "$(printf '%s' "$cmd" | sed "s|$T/|OUT/|")"
done
cmd="$TOOL flow $T/flow_131.png $T/flow_171.png -q -o $T/flow.flo --vis $T/flow_reds.png"
$cmd || { echo "figures: failed: $cmd"; exit 2; }
log "$(printf '%s' "$cmd" | sed "s|$T/|OUT/|g")"

# all made: into place (a failure above leaves the previous pictures)
for f in methods_reds.png methods_real.png flow_reds.png figures.txt; do
    cp "$T/$f" "$OUT/$f.tmp" && mv "$OUT/$f.tmp" "$OUT/$f" || { echo "figures: cannot write $OUT/$f"; rm -f "$OUT/$f.tmp"; exit 2; }
done
cat "$OUT/figures.txt"
echo "figures: wrote $OUT/methods_reds.png, $OUT/methods_real.png, $OUT/flow_reds.png, $OUT/figures.txt"
