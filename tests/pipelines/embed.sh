#!/bin/sh
# The embedding example (pipelines/ti-receive.cpp, docs/embedding.md) as a receiving site:
# pipelines/site-sender.sh sends on 127.0.0.1, ti-receive must print 5 decoded clouds that follow
# the documented layout, each with its decoded skeleton of 17 links, and exit 0.
set -eu
root=$1
receive=$2
out=$(mktemp -d)
. "$root/tests/common/site_key.sh"
spid=""
trap '[ -n "$spid" ] && kill "$spid" 2>/dev/null; rm -rf "$out"' EXIT
port=$((30000 + ($$ % 2000) * 10))
"$receive" --key-file "$TI_KEY_FILE" --port "$port" --frames 5 --timeout 30 > "$out/receive.log" 2>&1 &
rpid=$!
sleep 1
TI_KEY_INTERVAL=30 "$root/pipelines/site-sender.sh" 127.0.0.1 "$port" 90 > "$out/send.log" 2>&1 &
spid=$!
status=0
wait "$rpid" || status=$?
cat "$out/receive.log"
[ "$status" -eq 0 ] || { echo "ti-receive failed ($status)"; exit 1; }
grep -q "^ti-receive: 5 clouds$" "$out/receive.log" || { echo "not 5 clouds"; exit 1; }
n=$(grep -c "points, centre .*; skeleton of 17 links (decoded)" "$out/receive.log" || true)
[ "$n" -eq 5 ] || { echo "$n clouds with their skeleton, not 5"; exit 1; }
