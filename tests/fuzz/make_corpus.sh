#!/usr/bin/env bash
# Regenerates the generated seeds of tests/fuzz/corpus: the studio filmed at a small size through
# the project's own elements (tiplyenc, tirgbdenc, tiskelenc, rtptiskelpay), then cut into each
# target's input format by make_seeds, which also writes the rig, skeleton, pose, calibration and
# caps seeds with the project's writers; and the BVH seeds, the project's own test motions cut to
# a few frames. Hand-written seeds (none are overwritten) stay as they are.
#
# Usage: tests/fuzz/make_corpus.sh [BUILD_DIR] [FUZZ_BUILD_DIR]
#   BUILD_DIR       the normal build, for the plugin (default: build)
#   FUZZ_BUILD_DIR  a build with -Dfuzzing=true, for make_seeds (default: build-fuzz)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-"$root/build"}
fuzz_build=${2:-"$root/build-fuzz"}
corpus="$root/tests/fuzz/corpus"
capture=$(mktemp -d)
trap 'rm -rf "$capture"' EXIT

ninja -C "$build" plugins/libgstteleimmersion.so >/dev/null
ninja -C "$fuzz_build" tests/fuzz/make_seeds >/dev/null
export GST_PLUGIN_PATH="$build/plugins"
mkdir -p "$capture/ply" "$capture/rgbd" "$capture/skel"

# The 12 studio clusters' true depth at 128 x 96, fused: PLY files, and the skeleton codec's
# frames (a key frame and two delta frames) both as they are and as rtptiskelpay's packets.
studio() {
  local frames=$1 sources="" c
  for c in $(seq 0 11); do
    sources="$sources tistudiosrc cluster=$c output=rgbd num-buffers=$frames !"
    sources="$sources video/x-ti-rgbd,width=128,height=96 ! queue ! f.sink_$c"
  done
  echo "$sources"
}
# shellcheck disable=SC2046 # the source list is meant to split into words
gst-launch-1.0 -q tifuse name=f ! tiplyenc ! multifilesink location="$capture/ply/%03d.ply" \
  $(studio 1)
# shellcheck disable=SC2046
gst-launch-1.0 -q tifuse name=f ! tiskelenc ! tee name=t \
  t. ! queue ! multifilesink location="$capture/skel/%03d.bin" \
  t. ! queue ! rtptiskelpay mtu=1400 ! rtpstreampay ! filesink location="$capture/rtp.bin" \
  $(studio 3)
# One cluster's depth and colour at 64 x 48 through the cluster link's codec.
gst-launch-1.0 -q tistudiosrc cluster=0 output=rgbd num-buffers=4 ! \
  video/x-ti-rgbd,width=64,height=48 ! tirgbdenc ! multifilesink location="$capture/rgbd/%03d.bin"

# (no leak check: GLib keeps allocations of its own until exit)
ASAN_OPTIONS=detect_leaks=0 "$fuzz_build/tests/fuzz/make_seeds" "$corpus" "$capture"

# BVH: each of the project's test motions with its hierarchy and its first three frames.
mkdir -p "$corpus/fuzz_bvh"
for f in "$root"/tests/data/motion/*.bvh; do
  awk 'motion && /^Frames:/ { print "Frames: 3"; next }
       motion && /^Frame Time:/ { print; data = 1; next }
       data { if (++n > 3) exit }
       /^MOTION/ { motion = 1 }
       { print }' "$f" >"$corpus/fuzz_bvh/$(basename "$f")"
done
du -sh "$corpus"/*
