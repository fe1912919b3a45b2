#!/bin/sh
# The 12 colour views of the synthetic studio tiled 4 x 3 into one PNG per frame, with
# gst-launch-1.0 only.
#
# Usage: pipelines/studio-tiles.sh [FRAMES] [OUT_DIR] [WIDTH]
#   FRAMES   number of frames (default 15: one second)
#   OUT_DIR  where the PNG files go (default studio-tiles), as tiles-0000.png, ...
#   WIDTH    width of one view (default 320; the height is 3/4 of it)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins). Add `motion=FILE.bvh` to the
# sources below to play a BVH file instead of the tai-chi form.
set -eu
frames=${1:-15}
out=${2:-studio-tiles}
w=${3:-320}
h=$((w * 3 / 4))
mkdir -p "$out"
pads=""
sources=""
i=0
while [ $i -lt 12 ]; do
  pads="$pads sink_$i::xpos=$(( (i % 4) * w )) sink_$i::ypos=$(( (i / 4) * h ))"
  sources="$sources tistudiosrc cluster=$i output=colour num-buffers=$frames !"
  sources="$sources video/x-raw,width=$w,height=$h,framerate=15/1 ! mix.sink_$i"
  i=$((i + 1))
done
# shellcheck disable=SC2086 # the pad and source lists are meant to split into words
exec gst-launch-1.0 -q compositor name=mix background=black $pads ! \
  video/x-raw,width=$((4 * w)),height=$((3 * h)) ! videoconvert ! \
  pngenc compression-level=1 ! multifilesink location="$out/tiles-%04d.png" $sources
