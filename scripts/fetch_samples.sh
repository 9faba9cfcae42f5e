#!/usr/bin/env bash
# Fetches the real stereo data the project is measured on, from Debian 12's
# opencv-doc package (examples/data), into data/opencv-samples/ (not committed):
#   left01..right14.jpg  OpenCV's chessboard stereo pairs (9x6 inner corners)
#   aloeL.jpg aloeR.jpg aloeGT.png  the Middlebury Aloe pair with ground truth
# Idempotent: does nothing when the files are already there. Uses the
# installed package when present, otherwise `apt-get download` (no root
# needed) and unpacks only the files it needs.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DEST="${1:-$ROOT/data/opencv-samples}"
SRC_IN_PKG="usr/share/doc/opencv-doc/examples/data"

FILES=(aloeL.jpg aloeR.jpg aloeGT.png)
for n in 01 02 03 04 05 06 07 08 09 11 12 13 14; do
  FILES+=("left$n.jpg" "right$n.jpg")
done

have_all() {
  for f in "${FILES[@]}"; do [ -s "$DEST/$f" ] || return 1; done
}

if have_all; then
  echo "fetch_samples: ${#FILES[@]} files present in $DEST"
  exit 0
fi
mkdir -p "$DEST"

if [ -d "/$SRC_IN_PKG" ] && [ -s "/$SRC_IN_PKG/aloeL.jpg" ]; then
  for f in "${FILES[@]}"; do cp "/$SRC_IN_PKG/$f" "$DEST/$f"; done
else
  WORK="$(mktemp -d)"
  trap 'rm -rf "$WORK"' EXIT
  echo "fetch_samples: downloading opencv-doc (about 96 MB) from Debian"
  (cd "$WORK" && apt-get download -q opencv-doc >/dev/null 2>"$WORK/err" ) || {
    echo "fetch_samples: apt-get download opencv-doc failed:" >&2
    cat "$WORK/err" >&2
    exit 1
  }
  deb="$(ls "$WORK"/opencv-doc_*.deb)"
  members=()
  for f in "${FILES[@]}"; do members+=("./$SRC_IN_PKG/$f"); done
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$WORK" "${members[@]}"
  for f in "${FILES[@]}"; do
    mv "$WORK/$SRC_IN_PKG/$f" "$DEST/$f.part" && mv "$DEST/$f.part" "$DEST/$f"
  done
fi

have_all || { echo "fetch_samples: some files missing in $DEST" >&2; exit 1; }
echo "fetch_samples: ${#FILES[@]} files in $DEST"
