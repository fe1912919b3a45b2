#!/bin/sh
# pipelines/studio-views.sh (gst-launch-1.0 only) must write one PNG of the six views per frame,
# of the right size; and ticompare must find a PLY round trip of the same fused
# clouds identical, in a gst-launch-1.0 pipeline, with a summary at the end.
set -eu
root=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$root/pipelines/studio-views.sh" 2 "$out" 480
for f in views-0000.png views-0001.png; do
  test -s "$out/$f" || { echo "missing $f"; exit 1; }
  # PNG: the IHDR chunk holds width and height as 32-bit big-endian at bytes 16..23.
  size=$(od -An -tx1 -j16 -N8 "$out/$f" | tr -d ' \n')
  test "$size" = "000001e0000000f0" || { echo "$f: unexpected size $size (want 480x240)"; exit 1; }
done
test ! -e "$out/views-0002.png" || { echo "more files than frames"; exit 1; }

sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=2 ! queue ! f.sink_$i"
  i=$((i + 1))
done
# shellcheck disable=SC2086
gst-launch-1.0 -m tifuse name=f ! tee name=t \
  t. ! queue ! c.reference \
  t. ! queue ! tiplyenc ! tiplydec ! c.test \
  ticompare name=c render-width=160 render-height=120 ! fakesink $sources > "$out/log.txt" 2>&1 || {
  cat "$out/log.txt"; exit 1; }
grep -q "ti-compare-summary, frames=(guint64)2, unmatched-reference=(guint64)0, unmatched-test=(guint64)0, psnr-db-mean=(double)inf" "$out/log.txt" || {
  echo "no summary of 2 identical frames:"; grep ti-compare "$out/log.txt"; exit 1; }
echo "ok: 2 frames of six views, 480x240; a PLY round trip measured identical by ticompare"
