#!/bin/sh
# pipelines/board-capture.sh (gst-launch-1.0 only) must write the capture folder ti-calibrate
# reads: one PNG per camera and frame, grey for the monochrome cameras and RGB for the colour one;
# ti-calibrate must read it, and refuse a capture too short to calibrate with a message naming the
# camera, without writing a rig file.
set -eu
root=$1
calibrate=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$root/pipelines/board-capture.sh" "$out/capture" 24
n=$(ls "$out/capture" | wc -l)
test "$n" -eq $((12 * 4 * 24)) || { echo "expected 1152 images, found $n"; exit 1; }
# PNG: byte 25 of the file is the IHDR colour type (0 grey, 2 RGB).
type_of() { od -An -tu1 -j25 -N1 "$1" | tr -d ' '; }
test "$(type_of "$out/capture/cluster-7-reference-000003.png")" = 0 || { echo "not grey"; exit 1; }
test "$(type_of "$out/capture/cluster-7-colour-000003.png")" = 2 || { echo "not RGB"; exit 1; }
test -e "$out/capture/cluster-11-third-000023.png" || { echo "missing the last frame"; exit 1; }
if "$calibrate" --images "$out/capture" --out "$out/rig.yaml" > "$out/log" 2>&1; then
  echo "ti-calibrate accepted a capture of 24 frames"; cat "$out/log"; exit 1
fi
grep -q "1152 images" "$out/log" || { echo "the folder was not read:"; cat "$out/log"; exit 1; }
grep -q "saw the whole board in [0-9]* frames; at least 8 are needed" "$out/log" ||
  { echo "no clear error:"; cat "$out/log"; exit 1; }
test ! -e "$out/rig.yaml" || { echo "a rig file was written"; exit 1; }
echo "ok: 1152 images in the layout ti-calibrate reads; a short capture refused: $(grep -o 'cluster [0-9]* [a-z]* saw.*frames;' "$out/log")"
