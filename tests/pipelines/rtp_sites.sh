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
spid=""
rpid=""
trap '[ -n "$spid" ] && kill "$spid" 2>/dev/null; [ -n "$rpid" ] && kill "$rpid" 2>/dev/null; rm -rf "$out"' EXIT
port=$((20000 + ($$ % 2000) * 10))
TI_KEY_INTERVAL=1000 GST_DEBUG=tiskelenc:4 \
  "$root/pipelines/site-sender.sh" 127.0.0.1 "$port" 120 > "$out/send.log" 2>&1 &
spid=$!
# Well after the sender's first key frame (its start takes a second or two).
sleep 4
TI_SINK=fakesink TI_RECORD="$out/session.gdp" GST_DEBUG=tiskeldec:4,rtptiskeldepay:4 \
  "$root/pipelines/site-receiver.sh" 127.0.0.1 "$port" > "$out/recv.log" 2>&1 &
rpid=$!
wait "$spid" || { echo "the sender failed:"; cat "$out/send.log"; exit 1; }
spid=""
sleep 1
kill -INT "$rpid"
wait "$rpid" || true
rpid=""
keys=$(sed -n 's/.* \([0-9]*\) frames (\([0-9]*\) key).*/\2/p' "$out/send.log")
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
