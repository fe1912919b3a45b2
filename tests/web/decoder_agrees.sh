#!/bin/sh
# The JavaScript decoder (web/skel-decoder.js) against tiskeldec: records the synthetic studio's
# twelve clusters fused and coded by tiskelenc, decodes the recording with tiskeldec into PLY
# clouds, and runs tests/web/decoder_agrees.mjs on both.
#
#   tests/web/decoder_agrees.sh SOURCE_ROOT [RECORDING...]
#
# RECORDING names one of the recordings below (default: true-25 trinocular-bitrate):
#   true-25             true depth, residual level 25, a key frame every 15 frames
#   true-100            true depth, residual level 100
#   true-0              true depth, residual level 0 (delta frames: the pose alone)
#   trinocular-25       titrinocular depth (noisy input: the encoder smooths and filters), level 25
#   trinocular-bitrate  titrinocular depth, bitrate=300 (the rate controller picks the levels)
#
# GST_PLUGIN_PATH must point at the build's plugin (the meson test env sets it). Without node or
# web/node_modules the test is skipped (exit 77), unless CI=true, where that is a failure.
set -eu

root=${1:?usage: decoder_agrees.sh SOURCE_ROOT [RECORDING...]}
shift
[ $# -gt 0 ] || set -- true-25 trinocular-bitrate

needs="node modules" test_name=decoder_agrees
# shellcheck source=tests/web/need_web.sh
. "$root/tests/web/need_web.sh"

work=$(mktemp -d "${TMPDIR:-/tmp}/decoder-agrees.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM

for name in "$@"; do
  case "$name" in
    true-25) depth=true; frames=30; enc="residual-level=25 key-frame-interval=15" ;;
    true-100) depth=true; frames=20; enc="residual-level=100 key-frame-interval=10" ;;
    true-0) depth=true; frames=20; enc="residual-level=0 key-frame-interval=10" ;;
    trinocular-25) depth=trinocular; frames=30; enc="residual-level=25 key-frame-interval=15" ;;
    trinocular-bitrate) depth=trinocular; frames=30; enc="bitrate=300 key-frame-interval=15" ;;
    *) echo "decoder_agrees: unknown recording '$name'" >&2; exit 2 ;;
  esac
  src=""
  for i in 0 1 2 3 4 5 6 7 8 9 10 11; do
    if [ "$depth" = true ]; then
      src="$src tistudiosrc cluster=$i output=rgbd num-buffers=$frames ! queue ! f.sink_$i"
    else
      src="$src tistudiosrc cluster=$i empty-frames=10 num-buffers=$((frames + 10)) !"
      src="$src titrinocular learn-frames=10 ! queue ! f.sink_$i"
    fi
  done
  dir="$work/$name"
  mkdir -p "$dir/ref"
  echo "decoder_agrees: recording $name ($depth depth, $enc)"
  # shellcheck disable=SC2086 # the pipeline descriptions are split into words on purpose
  gst-launch-1.0 -q tifuse name=f ! tiskelenc $enc ! gdppay ! filesink location="$dir/rec.gdp" $src
  gst-launch-1.0 -q filesrc location="$dir/rec.gdp" ! gdpdepay ! tiskeldec ! tiplyenc ! \
    multifilesink location="$dir/ref/cloud-%04d.ply"
  node "$root/tests/web/decoder_agrees.mjs" "$dir/rec.gdp" "$dir/ref"
  # Also at one point per cell, as the page draws by default (tiskeldec upsample=1).
  mkdir -p "$dir/ref1"
  gst-launch-1.0 -q filesrc location="$dir/rec.gdp" ! gdpdepay ! tiskeldec upsample=1 ! tiplyenc ! \
    multifilesink location="$dir/ref1/cloud-%04d.ply"
  node "$root/tests/web/decoder_agrees.mjs" "$dir/rec.gdp" "$dir/ref1" --upsample 1
done
