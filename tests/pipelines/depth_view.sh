#!/bin/sh
# pipelines/depth-view.sh (gst-launch-1.0 only) must write one 640x240 PNG per frame, and the
# depth half of a frame with the performer must be coloured where the learning frames are black.
set -eu
root=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$root/pipelines/depth-view.sh" 12 "$out" 1
for i in 0000 0011; do
  f="$out/depth-$i.png"
  test -s "$f" || { echo "missing $f"; exit 1; }
  # PNG: the IHDR chunk holds width and height as 32-bit big-endian at bytes 16..23.
  size=$(od -An -tx1 -j16 -N8 "$f" | tr -d ' \n')
  test "$size" = "00000280000000f0" || { echo "$f: unexpected size $size (want 640x240)"; exit 1; }
done
test ! -e "$out/depth-0012.png" || { echo "more files than frames"; exit 1; }
# The depth half alone, as raw grey: no depth while learning (all black), depth afterwards.
gst-launch-1.0 -q tistudiosrc cluster=1 empty-frames=10 num-buffers=12 ! titrinocular ! \
  tirgbdview mode=depth ! videoconvert ! video/x-raw,format=GRAY8 ! \
  multifilesink location="$out/raw-%02d.gray"
learning=$(tr -d '\000' < "$out/raw-00.gray" | wc -c)
performer=$(tr -d '\000' < "$out/raw-11.gray" | wc -c)
test "$learning" -eq 0 || { echo "depth while learning: $learning pixels"; exit 1; }
test "$performer" -gt 10000 || { echo "too little depth with the performer: $performer pixels"; exit 1; }
echo "ok: 12 frames 640x240; depth pixels while learning $learning, with the performer $performer"
