#!/bin/sh
# pipelines/studio-tiles.sh (gst-launch-1.0 only) must write one 1280x720 PNG per frame, and
# two runs must write identical files.
set -eu
root=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$root/pipelines/studio-tiles.sh" 2 "$out/a" 320
"$root/pipelines/studio-tiles.sh" 2 "$out/b" 320
for f in tiles-0000.png tiles-0001.png; do
  test -s "$out/a/$f" || { echo "missing $f"; exit 1; }
  # PNG: the IHDR chunk holds width and height as 32-bit big-endian at bytes 16..23.
  size=$(od -An -tx1 -j16 -N8 "$out/a/$f" | tr -d ' \n')
  test "$size" = "00000500000002d0" || { echo "$f: unexpected size $size (want 1280x720)"; exit 1; }
  cmp "$out/a/$f" "$out/b/$f" || { echo "$f differs between two runs"; exit 1; }
done
test ! -e "$out/a/tiles-0002.png" || { echo "more files than frames"; exit 1; }
echo "ok: 2 tiled frames, 1280x720, identical in two runs"
