#!/bin/sh
# Two gst-launch-1.0 processes on 127.0.0.1: pipelines/site-sender.sh, and site-receiver.sh
# started seconds later, so that it joins the stream between key frames. The receiver must ask
# for a key frame (it has none), rtpbin must carry the request to the sender as an RTCP picture
# loss indication, and the sender's encoder, whose own key frame interval (1000) leaves only the
# first key frame, must make another, from which the receiver decodes. The receiver records the
# session, and the recording must replay (pipelines/replay-session.sh) to as many frames.
set -eu
root=$1
out=$(mktemp -d)
. "$root/tests/common/site_key.sh"
spid=""
rpid=""
trap '[ -n "$spid" ] && kill "$spid" 2>/dev/null; [ -n "$rpid" ] && kill "$rpid" 2>/dev/null; rm -rf "$out"' EXIT
port=$((20000 + ($$ % 2000) * 10))
TI_KEY_INTERVAL=1000 GST_DEBUG=tiskelenc:6 \
  "$root/pipelines/site-sender.sh" 127.0.0.1 "$port" 120 > "$out/send.log" 2>&1 &
spid=$!
# Well after the sender's first key frame: once it has coded 15 frames (its start takes a few
# seconds, more on a loaded machine), or after a minute.
waited=0
while ! grep -q "frame 15 (" "$out/send.log" && [ "$waited" -lt 600 ]; do
  sleep 0.1
  waited=$((waited + 1))
done
TI_SINK=fakesink TI_RECORD="$out/session.gdp" GST_DEBUG=tiskeldec:4,rtptiskeldepay:4 \
  "$root/pipelines/site-receiver.sh" 127.0.0.1 "$port" > "$out/recv.log" 2>&1 &
rpid=$!
# The sender's frames are out within about 10 s of its start (120 at 15 frames/s). Its session
# may then hold its BYE, and with it its end of stream and exit: the receiver is stopped once the
# sender is done or 12 s after the receiver started, whichever comes first, and a sender still
# running 15 s later is stopped (it has sent everything; only its summary line is then missing).
waited=0
while kill -0 "$spid" 2>/dev/null && [ "$waited" -lt 12 ]; do
  sleep 1
  waited=$((waited + 1))
done
sleep 1
kill -INT "$rpid"
wait "$rpid" || true
rpid=""
waited=0
while kill -0 "$spid" 2>/dev/null && [ "$waited" -lt 15 ]; do
  sleep 1
  waited=$((waited + 1))
done
if kill -0 "$spid" 2>/dev/null; then
  echo "the sender did not end by itself (its RTCP session held the end of stream): stopped"
  kill "$spid"
  wait "$spid" || true
elif ! wait "$spid"; then
  echo "the sender failed:"
  cat "$out/send.log"
  exit 1
fi
spid=""
# Key frames: the encoder's summary when it ended by itself; otherwise the first one and one per
# request that reached it (it makes a key frame on the next frame).
keys=$(sed -n 's/.* \([0-9]*\) frames (\([0-9]*\) key).*/\2/p' "$out/send.log")
[ -n "$keys" ] || keys=$((1 + $(grep -c "key frame requested" "$out/send.log" || true)))
decoded=$(sed -n 's/.* \([0-9]*\) frames decoded (.*/\1/p' "$out/recv.log")
requests=$(grep -c "asking for a key frame" "$out/recv.log" || true)
echo "sender: ${keys:-?} key frames; receiver: ${decoded:-?} frames decoded, $requests key frame requests"
[ -n "$keys" ] && [ -n "$decoded" ] || { cat "$out/send.log" "$out/recv.log"; exit 1; }
[ "$requests" -ge 1 ] || { echo "the receiver asked for no key frame"; exit 1; }
[ "$keys" -ge 2 ] || { echo "no key frame request reached the sender"; cat "$out/send.log"; exit 1; }
[ "$decoded" -ge 5 ] || { echo "too few frames decoded"; cat "$out/recv.log"; exit 1; }
# The receiver's recording replays to as many decoded frames.
TI_SINK=fakesink GST_DEBUG=tiskeldec:4 "$root/pipelines/replay-session.sh" "$out/session.gdp" \
  > "$out/replay.log" 2>&1 || { cat "$out/replay.log"; exit 1; }
replayed=$(sed -n 's/.* \([0-9]*\) frames decoded (.*/\1/p' "$out/replay.log")
echo "replay of the receiver's recording: ${replayed:-?} frames decoded"
[ "$replayed" = "$decoded" ] || { echo "the replay decoded ${replayed:-?} frames, not $decoded"; exit 1; }
