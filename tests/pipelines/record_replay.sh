#!/bin/sh
# A session's coded frames recorded the way pipelines/site-receiver.sh records them (gdppay to a
# file) must replay through pipelines/replay-session.sh to the same decoded clouds, byte for
# byte: the studio's fused performer, coded, decoded and written as PLY files once live and
# once from the recording.
set -eu
root=$1
out=$(mktemp -d)
. "$root/tests/common/site_key.sh"
trap 'rm -rf "$out"' EXIT
sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=6 ! queue ! f.sink_$i"
  i=$((i + 1))
done
# shellcheck disable=SC2086 # the source list is meant to split into words
gst-launch-1.0 -q tifuse name=f ! tiskelenc key-frame-interval=4 ! \
  tee name=rec ! queue ! gdppay ! filesink location="$out/session.gdp" \
  rec. ! queue ! tiskeldec ! tiplyenc ! multifilesink location="$out/live-%04d.ply" \
  $sources > "$out/record.log" 2>&1 || { cat "$out/record.log"; exit 1; }
TI_SINK="tiplyenc ! multifilesink location=$out/replay-%04d.ply" \
  "$root/pipelines/replay-session.sh" "$out/session.gdp" > "$out/replay.log" 2>&1 || {
  cat "$out/replay.log"; exit 1; }
n=0
for f in "$out"/live-*.ply; do
  r="$out/replay-${f##*/live-}"
  cmp -s "$f" "$r" || { echo "${f##*/}: the replay differs"; exit 1; }
  n=$((n + 1))
done
[ "$n" -eq 6 ] || { echo "$n decoded frames, not 6"; exit 1; }
[ ! -e "$out/replay-0006.ply" ] || { echo "more frames replayed than recorded"; exit 1; }
echo "6 frames recorded ($(wc -c < "$out/session.gdp") bytes) and replayed to the same clouds"
