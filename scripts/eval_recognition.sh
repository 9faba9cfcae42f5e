#!/usr/bin/env bash
# The thesis 4.6 evaluation of multiscale nominal-frequency recognition on the
# simulator's signs, the NCC baseline beside it, and the same through the CLI:
#   1. `raven library eval`: builds the library from the default views (the
#      same library as build/signs.ravenlib, see 2), adds the thesis-signature
#      ablation and the NCC baseline; README table, per-sign detail,
#      threshold characteristics as PNG;
#   2. `raven library views` + `raven library build`: the default library
#      rebuilt from PNGs, byte-identical to build/signs.ravenlib;
#   3. `raven recognize` on the saved 10 m test crops, scored here.
#   (1b. the same evaluation with --camera hd.)
# Usage: scripts/eval_recognition.sh [BUILD_DIR]   (env: OUT, IMAGES_PER_SIGN)
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/raven"
LIB="$BUILD/signs.ravenlib"
OUT=${OUT:-out/recognition}
N=${IMAGES_PER_SIGN:-20}
[[ -x "$BIN" && -f "$LIB" ]] || { echo "eval_recognition.sh: build $BIN and $LIB first" >&2; exit 1; }
mkdir -p "$OUT"

"$BIN" library eval --out "$OUT/report" --images-per-sign "$N" --save-images
# The same evaluation through the simulator's hd camera (1280x720): the
# signs at 10/25/50 m are 83/33/17 px across instead of 12/5/2.3 px.
"$BIN" library eval --camera hd --out "$OUT/report-hd" --images-per-sign "$N"

"$BIN" library views --out "$OUT/views" --quiet
"$BIN" library build --images "$OUT/views" --out "$OUT/signs-from-pngs.ravenlib" --quiet
if cmp -s "$LIB" "$OUT/signs-from-pngs.ravenlib"; then
  echo "library rebuilt from PNGs: identical to $LIB"
else
  echo "library rebuilt from PNGs: DIFFERS from $LIB" >&2
  exit 1
fi

# CLI path: every 10 m crop through `raven recognize`, correct = own label
# for a library sign, null for a distractor.
correct=0 total=0
while IFS= read -r line; do
  image=$(sed -E 's/.*"image":"([^"]*)".*/\1/' <<<"$line")
  label=$(sed -E 's/.*"label":("[^"]*"|null).*/\1/' <<<"$line" | tr -d '"')
  sign=$(basename "$(dirname "$image")")
  case "$sign" in
    crosswalk|do-not-enter|merge-left|stop|yield) want="$sign" ;;
    *) want=null ;;
  esac
  total=$((total + 1))
  [[ "$label" == "$want" ]] && correct=$((correct + 1))
done < <("$BIN" recognize --library "$LIB" "$OUT"/report/images/010m/*/*.png)
echo "raven recognize on the 10 m crops: $correct / $total correct"
