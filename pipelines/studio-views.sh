#!/bin/sh
# The studio performer as a remote site would show it: the 12 clusters' true depth fused
# (tifuse), the skeleton fitted (tiskeltrack), and tirender's six views 60 degrees apart with the
# fitted skeleton in green, one PNG per frame, with gst-launch-1.0 only.
#
# Usage: pipelines/studio-views.sh [FRAMES] [OUT_DIR] [WIDTH]
#   FRAMES   number of frames (default 15: one second)
#   OUT_DIR  where the PNG files go (default studio-views), as views-0000.png, ...
#   WIDTH    width of the picture (default 960; the height is half of it, each view a third of
#            the width)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins). Add `motion=FILE.bvh` to the
# sources below to play a BVH file instead of the tai-chi form.
set -eu
frames=${1:-15}
out=${2:-studio-views}
w=${3:-960}
h=$((w / 2))
mkdir -p "$out"
sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=$frames ! queue ! f.sink_$i"
  i=$((i + 1))
done
# shellcheck disable=SC2086 # the source list is meant to split into words
exec gst-launch-1.0 -q tifuse name=f ! tiskeltrack ! \
  tirender tiled=true width=$w height=$h show-skeleton=true ! video/x-raw,format=RGB ! \
  pngenc compression-level=1 ! multifilesink location="$out/views-%04d.png" $sources
