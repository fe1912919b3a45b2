#!/bin/sh
# Depth from the synthetic studio with gst-launch-1.0 only: one cluster's four cameras ->
# titrinocular (rectify, subtract the background, match the triplet) -> tirgbdview (depth
# colour-mapped, red near and blue far, beside the registered colour) -> one PNG per frame.
#
# Usage: pipelines/depth-view.sh [FRAMES] [OUT_DIR] [CLUSTER]
#   FRAMES   number of frames (default 25); the first 10 show the empty studio, from which
#            titrinocular learns the background, so they have no depth
#   OUT_DIR  where the PNG files go (default depth-view), as depth-0000.png, ...
#   CLUSTER  which of the 12 clusters (default 0)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
frames=${1:-25}
out=${2:-depth-view}
cluster=${3:-0}
mkdir -p "$out"
exec gst-launch-1.0 -q tistudiosrc cluster="$cluster" empty-frames=10 num-buffers="$frames" ! \
  titrinocular learn-frames=10 ! tirgbdview ! videoconvert ! pngenc compression-level=1 ! \
  multifilesink location="$out/depth-%04d.png"
