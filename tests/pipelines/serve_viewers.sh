#!/usr/bin/env bash
# ti-serve's RTSP viewers (docs/serving.md), with plain rtspsrc as any client would use it:
# 1. Four clients join the live studio site one second apart (key frames only every 300 frames,
#    so none can wait for a periodic one): each decodes from its first frame on, that frame a
#    key frame (the join cache's), and then every frame in order.
# 2. A client that loses 1 % of its packets: its decoder's key frame requests (RTCP PLI from
#    rtspsrc's session) bring key frames from the live encoder, and it goes on decoding.
# 3. The same client on a recording: ti-serve resends it the join cache instead.
# Usage: serve_viewers.sh SOURCE_ROOT TI_SERVE
set -u
root=$1 serve=$2
# shellcheck source=tests/common/serve.sh
. "$root/tests/common/serve.sh"
# Waits for ti-serve (log $1) to have sent at least $2 frames.
wait_frames() {
  for _ in $(seq 600); do
    n=$(sed -n 's/.* \([0-9]*\) frames (.*/\1/p' "$1" | tail -1)
    [ "${n:-0}" -ge "$2" ] && return 0
    sleep 0.1
  done
  cat "$1"
  fail "ti-serve sent no $2 frames"
}
# client NAME URL SECONDS [ELEMENTS before the depayloader]: tiskeldec's messages in $out/NAME.log
client() {
  local name=$1 url=$2 secs=$3 extra=${4:-}
  # shellcheck disable=SC2086 # the extra elements split into words
  timeout -s INT "$secs" gst-launch-1.0 -m -e rtspsrc location="$url" latency=100 ! $extra \
    rtptiskeldepay ! tiskeldec post-messages=true max-errors=-1 ! fakesink >"$out/$name.log" 2>&1
}
# frames NAME: "number key" per decoded frame
frames() {
  grep -o 'ti-skeldec, timestamp=(guint64)[0-9]*, frame-number=(uint)[0-9]*, key=(boolean)[a-z]*' \
    "$out/$1.log" | sed 's/.*frame-number=(uint)\([0-9]*\), key=(boolean)\([a-z]*\)/\1 \2/'
}

# 1. Four clients of the live site.
"$serve" --key-interval 300 --rtsp-port 28654 --http-port 0 >"$out/serve.log" 2>&1 &
pids+=($!)
wait_serving "$out/serve.log"
wait_frames "$out/serve.log" 15  # the stream is on: every client joins after its key frame
for i in 0 1 2 3; do
  (sleep "$i"; client "c$i" rtsp://127.0.0.1:28654/site 4) &
done
wait_clients() { while [ "$(jobs -pr | wc -l)" -gt "${#pids[@]}" ]; do sleep 0.2; done; }
wait_clients
for i in 0 1 2 3; do
  frames "c$i" >"$out/c$i.frames"
  n=$(wc -l <"$out/c$i.frames")
  [ "$n" -ge 20 ] || { tail -5 "$out/c$i.log"; fail "client $i decoded $n frames (fewer than 20)"; }
  read -r first key <"$out/c$i.frames"
  [ "$key" = true ] || fail "client $i: its first decoded frame ($first) is no key frame"
  awk -v c="$i" 'NR > 1 && $1 != prev + 1 { print "FAIL: client " c ": frame " $1 " after " prev; bad = 1 }
    { prev = $1 } END { exit bad }' "$out/c$i.frames" || fail "client $i skipped frames"
  echo "ok: client $i joined at frame $first and decoded $n frames in order"
done
grep -q 'joins 4' "$out/serve.log" || { tail -3 "$out/serve.log"; fail "ti-serve did not count 4 joins"; }

# lossy NAME URL WHAT: a client losing 1 % of its packets for 6 s decodes at least 20 frames, of
# which key frames other than its first one (the join cache's): those its requests brought.
lossy() {
  client "$1" "$2" 6 "identity drop-probability=0.01 !"
  frames "$1" >"$out/$1.frames"
  keys=$(grep -c ' true$' "$out/$1.frames")
  n=$(wc -l <"$out/$1.frames")
  [ "$keys" -ge 2 ] && [ "$n" -ge 20 ] ||
    { tail -3 "$out/$1.log"; fail "$3: a client losing packets decoded $n frames with $keys key frames"; }
  echo "ok: $3: a client losing 1 % of its packets: $n frames, $keys key frames"
}

# 2. Losses on a client of the live site: its key frame requests bring key frames.
lossy lossy rtsp://127.0.0.1:28654/site "live site (key frames from the encoder)"
kill -INT "${pids[0]}"
wait "${pids[0]}"
requests=$(tail -1 "$out/serve.log" | sed -n 's/.*key frame requests \([0-9]*\).*/\1/p')
[ "${requests:-0}" -ge 1 ] || { tail -3 "$out/serve.log"; fail "ti-serve saw no key frame request"; }
echo "ok: ti-serve answered $requests key frame requests"

# 3. The same on a recording: the join cache is resent.
record_studio "$out/rec.gdp" 60 "key-frame-interval=60"
"$serve" --replay "$out/rec.gdp" --rtsp-port 28656 --http-port 0 >"$out/replay.log" 2>&1 &
pids+=($!)
wait_serving "$out/replay.log"
lossy replay rtsp://127.0.0.1:28656/site "recording (the join cache resent)"
