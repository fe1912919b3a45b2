#!/bin/sh
# pipelines/local-loop.sh: both sites in one gst-launch-1.0 pipeline over 127.0.0.1. The decoded
# clouds go to files (one per frame); at least 25 must arrive within 90 s of the 30 studio frames
# sent, each a cloud buffer of the documented layout (magic "TICL"). (With live sources tifuse may
# fuse one studio frame twice, once without a late cluster, so there can be more than 30.)
set -eu
root=$1
out=$(mktemp -d)
pid=""
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; rm -rf "$out"' EXIT
port=$((32000 + ($$ % 2000) * 10))
TI_SINK="multifilesink location=$out/cloud-%05d.bin" "$root/pipelines/local-loop.sh" 30 "$port" \
  > "$out/loop.log" 2>&1 &
pid=$!
n=0
waited=0
while [ "$waited" -lt 90 ]; do
  sleep 1
  waited=$((waited + 1))
  n=$(find "$out" -name 'cloud-*.bin' | wc -l)
  [ "$n" -ge 30 ] && break
  kill -0 "$pid" 2>/dev/null || { echo "the loop stopped:"; cat "$out/loop.log"; exit 1; }
done
# One second more for a last frame on its way, then stop the loop.
sleep 1
kill -INT "$pid"
wait "$pid" || true
pid=""
n=$(find "$out" -name 'cloud-*.bin' | wc -l)
echo "local loop: $n clouds decoded from 30 studio frames in about $waited s"
[ "$n" -ge 25 ] || { cat "$out/loop.log"; exit 1; }
for f in "$out"/cloud-*.bin; do
  [ "$(head -c 4 "$f")" = "TICL" ] || { echo "$f is not a cloud buffer"; exit 1; }
done
