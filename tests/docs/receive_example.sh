#!/usr/bin/env bash
# The Python example (docs/examples/receive.py), run as docs/embedding.md says, against live
# senders:
# 1. ti-serve replaying a 30-frame recording over RTSP: every cloud received, and each cloud's
#    arrays (xyz float32, rgb uint8, read by the documented layout) the same bytes as the C++
#    reader's of the same frame (cloud_digest: tiskeldec and cloud_from_buffer), with joints.
# 2. ti-serve's live studio site over RTSP: 30 consecutive clouds with their joints.
# 3. A sending site (pipelines/site-sender.sh, SRTP) on a UDP port with --port --key-file.
# Usage: receive_example.sh SOURCE_ROOT CLOUD_DIGEST TI_SERVE
set -u
root=$1 digest=$2 serve=$3
# shellcheck source=tests/common/serve.sh
. "$root/tests/common/serve.sh"

# The example is run as the docs write it, with the python3 on the PATH (it runs itself again
# with Debian's when that one lacks the bindings); skipped when neither has them.
py=""
for cand in python3 /usr/bin/python3; do
  if "$cand" -c 'import gi, numpy; gi.require_version("Gst", "1.0")' 2>/dev/null; then
    py=$cand
    break
  fi
done
[ -n "$py" ] && py=python3
if [ -z "$py" ]; then
  if [ "${CI:-}" = true ]; then
    fail "no python3 with PyGObject, GStreamer's bindings and numpy (scripts/install-deps.sh installs python3-gi python3-gst-1.0 python3-numpy)"
  fi
  echo "SKIP: no python3 with gi and numpy"; exit 77
fi

record_studio "$out/rec.gdp" 30 "residual-level=25 key-frame-interval=15"
"$digest" "$out/rec.gdp" >"$out/want.txt" || fail "cloud_digest"
[ "$(wc -l <"$out/want.txt")" -eq 30 ] || fail "the C++ reader decoded $(wc -l <"$out/want.txt") clouds, not 30"

# 1. The recording over RTSP (it starts playing when the example joins).
"$serve" --replay "$out/rec.gdp" --frames 30 --rtsp-port 28554 --http-port 0 --quiet \
  >"$out/serve1.log" 2>&1 &
pids+=($!)
wait_serving "$out/serve1.log"
timeout 60 "$py" "$root/docs/examples/receive.py" --url rtsp://127.0.0.1:28554/site --frames 30 \
  >"$out/got1.txt" 2>"$out/err1.txt" || { cat "$out/err1.txt" "$out/serve1.log"; fail "receive.py --url (replay)"; }
grep '^cloud ' "$out/got1.txt" |
  sed -E 's/^(cloud frame=[0-9]+ points=[0-9]+) .* (xyz-crc=[0-9a-f]+ rgb-crc=[0-9a-f]+) .*/\1 \2/' \
  >"$out/got1.cmp"
if ! diff "$out/want.txt" "$out/got1.cmp" >"$out/diff1.txt"; then
  head -20 "$out/diff1.txt"
  fail "receive.py's arrays differ from the C++ reader's (above: < C++, > Python)"
fi
grep -q '^cloud frame=0 .* xyz=float32(\([0-9]*\), 3) rgb=uint8(\1, 3)' "$out/got1.txt" ||
  fail "no (N, 3) float32 and uint8 arrays in: $(head -1 "$out/got1.txt")"
joints=$(grep -c '^joints frame=[0-9]* pelvis=(' "$out/got1.txt")
[ "$joints" -eq 30 ] || fail "$joints of 30 clouds came with their joints"
echo "ok: replay over RTSP: 30 clouds, the same bytes as the C++ reader's, with joints"

# 2. The live studio site over RTSP. Key frames only every 300 frames, so that the join cache
# holds the stream from its first frame whenever the example joins.
"$serve" --frames 60 --key-interval 300 --rtsp-port 28556 --http-port 0 --quiet \
  >"$out/serve2.log" 2>&1 &
pids+=($!)
wait_serving "$out/serve2.log"
timeout 60 "$py" "$root/docs/examples/receive.py" --url rtsp://127.0.0.1:28556/site --frames 30 \
  >"$out/got2.txt" 2>"$out/err2.txt" || { cat "$out/err2.txt" "$out/serve2.log"; fail "receive.py --url (live)"; }
frames=$(grep '^cloud ' "$out/got2.txt" | sed 's/^cloud frame=\([0-9]*\) .*/\1/' | tr '\n' ' ')
want=$(seq -s ' ' 0 29)
[ "$frames" = "$want " ] || fail "live: frames '$frames', not 0..29"
[ "$(grep -c '^joints frame=[0-9]* pelvis=(' "$out/got2.txt")" -eq 30 ] || fail "live: clouds without joints"
echo "ok: live site over RTSP: frames 0..29, each with its joints"

# 3. A sending site over SRTP on a UDP port.
(umask 077; head -c 30 /dev/urandom | base64 >"$out/site.key")
timeout 60 "$py" "$root/docs/examples/receive.py" --port 28600 --key-file "$out/site.key" \
  --frames 20 --timeout 30 >"$out/got3.txt" 2>"$out/err3.txt" &
rx=$!
sleep 1
TI_KEY_FILE="$out/site.key" TI_KEY_INTERVAL=15 timeout 60 "$root/pipelines/site-sender.sh" \
  127.0.0.1 28600 90 >"$out/sender.log" 2>&1 &
pids+=($!)
wait "$rx" || { cat "$out/err3.txt"; tail -5 "$out/sender.log"; fail "receive.py --port --key-file"; }
n=$(grep -c '^cloud ' "$out/got3.txt")
[ "$n" -eq 20 ] || fail "site link: $n clouds, not 20"
echo "ok: a sending site over SRTP: 20 clouds"
