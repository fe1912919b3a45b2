#!/bin/sh
# rtptiskelpay's pacing (docs/rtp-payload.md, "Pacing"): 60 studio frames with a large key frame
# every 5 (tiskelenc grid-density=2 and quality 100: about 212 kB, 155 packets, against 7 kB for
# a delta frame) go in real time over 127.0.0.1 to a receiver whose udpsrc keeps the default
# socket buffer (net.core.rmem_default, 208 KiB here: about 92 packets). A queue that holds a key
# frame's packets gives the socket a thread of its own, so that decoding does not stop its
# reading (the default 200 buffers can fill up while the decoder is busy). No packet is dropped
# on purpose, so every frame, key frames included, must decode. Unpaced (TI_PAY_OPTIONS=pacing=0)
# every key frame's burst overflows the socket buffer and the receiver decodes next to nothing.
# Environment: TI_PAY_OPTIONS, rtptiskelpay's properties (default: none, so pacing is on).
set -eu
out=$(mktemp -d)
rpid=""
trap '[ -n "$rpid" ] && kill "$rpid" 2>/dev/null; rm -rf "$out"' EXIT
frames=60
port=$((40000 + ($$ % 2000) * 10))
# The stream, coded once ahead (not live: the sender below plays it in real time).
sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=$frames ! queue ! f.sink_$i"
  i=$((i + 1))
done
# shellcheck disable=SC2086 # the source list is meant to split into words
timeout 120 gst-launch-1.0 -q tifuse name=f ! \
  tiskelenc key-frame-interval=5 grid-density=2 model-jpeg-quality=100 \
    model-radius-quality=100 ! \
  gdppay ! filesink location="$out/stream.gdp" $sources > "$out/encode.log" 2>&1 || {
  cat "$out/encode.log"; exit 1; }
# The receiver: a plain udpsrc on 127.0.0.1 (no buffer-size); reuse=false, so that a port in use
# fails here instead of sharing the packets with another program.
caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-TI-SKEL,payload=96"
GST_DEBUG=tiskeldec:4,rtptiskeldepay:4 gst-launch-1.0 \
  udpsrc address=127.0.0.1 port="$port" reuse=false caps="$caps" ! queue max-size-buffers=0 ! \
  rtptiskeldepay ! tiskeldec ! fakesink > "$out/recv.log" 2>&1 &
rpid=$!
waited=0
until grep -q "Setting pipeline to PLAYING" "$out/recv.log"; do
  if ! kill -0 "$rpid" 2>/dev/null; then
    echo "the receiver did not start:"
    cat "$out/recv.log"
    exit 1
  fi
  [ "$waited" -lt 100 ] || { echo "the receiver did not start in 10 s"; exit 1; }
  sleep 0.1
  waited=$((waited + 1))
done
# The sender, in real time (udpsink syncs to the clock): about 4 s.
# shellcheck disable=SC2086 # the options are meant to split into words
GST_DEBUG=rtptiskelpay:4 timeout 60 gst-launch-1.0 filesrc location="$out/stream.gdp" ! \
  gdpdepay ! rtptiskelpay ${TI_PAY_OPTIONS:-} ! udpsink host=127.0.0.1 port="$port" \
  > "$out/send.log" 2>&1 || { echo "the sender failed:"; cat "$out/send.log"; exit 1; }
# The last packets on their way, then the receiver is stopped (RTP has no end of stream).
sleep 1
kill -INT "$rpid"
wait "$rpid" || true
rpid=""
sent=$(sed -n 's/.*rtptiskelpay.* \([0-9]* frames (.*\)/\1/p' "$out/send.log")
decoded=$(sed -n 's/.* \([0-9]*\) frames decoded (\([0-9]*\) key).*/\1 \2/p' "$out/recv.log")
[ -n "$decoded" ] || { cat "$out/send.log" "$out/recv.log"; exit 1; }
# shellcheck disable=SC2086 # the two counts are meant to split
set -- $decoded
echo "sender: ${sent:-?}; receiver: $1 frames ($2 key) decoded of $frames"
if [ "$1" -ne "$frames" ] || [ "$2" -ne $((frames / 5)) ]; then
  grep "asking for a key frame" "$out/recv.log" | head -5
  echo "frames were lost"
  exit 1
fi
