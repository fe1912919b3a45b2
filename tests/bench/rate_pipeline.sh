#!/bin/sh
# The rate control as a user runs it: the studio through gst-launch-1.0, tiskelenc bitrate=N, and
# every frame of the stream written as a file by multifilesink, so that the sizes are read from
# the stream itself. Prints, per bitrate, the mean rate, the worst sliding window of a second (15
# frames) against the target, how many such windows and how many consecutive seconds lie within
# 10 %, and the key frames' sizes (the frames without GST_BUFFER_FLAG_DELTA_UNIT are told by their
# first bytes: "TISK" opens a key frame).
#
# Usage: tests/bench/rate_pipeline.sh [FRAMES] [BITRATES] [INPUT]
#   FRAMES    frames of the performance at 15 frames/s (default 900: a minute)
#   BITRATES  kbit/s, comma-separated (default 500,1000,2000)
#   INPUT     truth (the clusters' true depth, default) or stereo (titrinocular depth)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins). Needs gst-launch-1.0 and awk.
set -eu
frames=${1:-900}
bitrates=${2:-500,1000,2000}
input=${3:-truth}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for kbps in $(echo "$bitrates" | tr ',' ' '); do
  sources=""
  i=0
  while [ $i -lt 12 ]; do
    if [ "$input" = stereo ]; then
      sources="$sources tistudiosrc cluster=$i num-buffers=$((frames + 3)) empty-frames=3 ! video/x-ti-cluster,width=320,height=240 ! titrinocular learn-frames=3 ! queue ! f.sink_$i"
    else
      sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=$frames ! queue ! f.sink_$i"
    fi
    i=$((i + 1))
  done
  rm -f "$work"/frame-*
  # shellcheck disable=SC2086 # the sources are meant to split into words
  gst-launch-1.0 -q tifuse name=f ! tiskelenc bitrate="$kbps" post-messages=false ! \
    multifilesink location="$work/frame-%05d.tisk" $sources > "$work/log" 2>&1 || {
    cat "$work/log" >&2
    exit 1
  }
  for f in "$work"/frame-*.tisk; do
    printf '%s %s\n' "$(wc -c < "$f")" "$(head -c 4 "$f" | tr -c 'A-Z' '.')"
  done | awk -v kbps="$kbps" -v input="$input" '
    { size[NR] = $1; if ($2 == "TISK") { keys++; key_bytes += $1 } total += $1 }
    END {
      target = kbps * 1000 / 8; worst = 0; inside = 0; windows = 0; blocks = 0; blocks_in = 0
      for (a = 1; a + 14 <= NR; a++) {
        sum = 0; for (k = a; k < a + 15; k++) sum += size[k]
        dev = sum / target - 1; if (dev * dev > worst * worst) worst = dev
        windows++; if (dev <= 0.1 && dev >= -0.1) inside++
        if ((a - 1) % 15 == 0) { blocks++; if (dev <= 0.1 && dev >= -0.1) blocks_in++ }
      }
      printf "%s, %d kbit/s: %d frames, mean %.1f kbit/s, worst 1 s window %+.1f %%, %d of %d windows and %d of %d seconds within 10 %%, %d key frames of %.1f kB\n", \
        input, kbps, NR, total * 8 / 1000 / (NR / 15), 100 * worst, inside, windows, blocks_in, blocks, keys, keys ? key_bytes / keys / 1000 : 0
    }'
done
