#!/bin/sh
# A calibration capture of the studio's whole rig, with gst-launch-1.0 only: twelve tistudiosrc
# showing the chessboard carried through the room (docs/calibration.md), each split into its
# four cameras by ticlusterdemux and written as PNG files in the layout ti-calibrate reads
# (cluster-<id>-<role>-<frame>.png). A real rig's capture program writes the same folder.
#
# Usage: pipelines/board-capture.sh [OUT_DIR] [FRAMES] [BOARD] [WIDTH]
#   OUT_DIR  where the PNG files go (default board-capture)
#   FRAMES   number of frames at 5 frames/s (default 620: 4 s on the floor, two turns of 60 s)
#   BOARD    the chessboard (default 9x6@0.08+0.04: 9 x 6 squares of 8 cm, 4 cm margin)
#   WIDTH    image width (default 320; the height is 3/4 of it)
# Then: build/pipelines/ti-calibrate --images OUT_DIR --board BOARD --out rig.yaml
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
out=${1:-board-capture}
frames=${2:-620}
board=${3:-9x6@0.08+0.04}
w=${4:-320}
h=$((w * 3 / 4))
mkdir -p "$out"
branches=""
i=0
while [ $i -lt 12 ]; do
  branches="$branches tistudiosrc cluster=$i board=$board num-buffers=$frames !"
  branches="$branches video/x-ti-cluster,width=$w,height=$h,framerate=5/1 ! ticlusterdemux name=d$i"
  for role in ref second third colour; do
    name=$role
    [ "$role" = ref ] && name=reference
    branches="$branches d$i.src_$role ! queue ! pngenc compression-level=1 !"
    branches="$branches multifilesink location=$out/cluster-$i-$name-%06d.png"
  done
  i=$((i + 1))
done
# shellcheck disable=SC2086 # the branch list is meant to split into words
exec gst-launch-1.0 -q $branches
