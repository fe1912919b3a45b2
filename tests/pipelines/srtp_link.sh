#!/bin/sh
# The site link protected with SRTP as a new user runs it (docs/security.md), on 127.0.0.1, with
# tcpdump capturing what is on the wire:
# 1. the main job (ti-demo with its defaults: a fresh key for the run) while a forging sender
#    (tests/faults/forging_sender.py) sends key frames in the clear under an SSRC of its own, key
#    frames under the real sender's SSRC through a sender with the wrong key (tisrtpenc with
#    another key file), and the real sender's first packets again. Checked: every frame site A
#    coded is decoded at site B; the clear, forged and replayed packets are all counted, each by
#    its kind, so none reached the decoder; no packet of the real stream on the wire holds the key
#    frame's magic (TISK) or a link name of the skeleton (pelvis). Then a SIGHUP: both sites roll
#    over to a new key (--rekey-delay 300), and no frame is lost to it;
# 2. the control: site-sender.sh with TI_INSECURE=1 on the wire holds both, so the check can fail;
# 3. a key file that others can read: ti-demo refuses it at once, naming the file.
# Needs tcpdump allowed to capture on lo (root, or CAP_NET_RAW); skipped otherwise, but for CI.
#
# Usage: tests/pipelines/srtp_link.sh ROOT TI_DEMO
set -eu
root=$1
demo=$2
out=$(mktemp -d)
pids=""
trap 'for p in $pids; do kill "$p" 2>/dev/null || true; done; rm -rf "$out"' EXIT
port=$((31000 + ($$ % 400) * 25))
cport=$((port + 12))  # the control's RTP port (RTCP + 1, back + 5), below port + 20
pcap="$root/tests/faults/pcap_udp.py"
fail() { echo "FAIL: $*"; exit 1; }
# Waits until FILE has a line matching TEXT, while process PID runs, SECONDS at most; then
# whether it has.
wait_line() {  # FILE TEXT PID SECONDS
  i=0
  while ! grep -q "$2" "$1" && kill -0 "$3" 2>/dev/null && [ $i -lt $(($4 * 10)) ]; do
    sleep 0.1
    i=$((i + 1))
  done
  grep -q "$2" "$1"
}

command -v tcpdump > /dev/null || fail "tcpdump is missing (scripts/install-deps.sh installs it)"
tcpdump -i lo -U -n -w "$out/wire.pcap" "udp and portrange $port-$((port + 19))" \
  2> "$out/tcpdump.log" &
tpid=$!
pids="$pids $tpid"
if ! wait_line "$out/tcpdump.log" "listening on" "$tpid" 10; then
  echo "tcpdump cannot capture on lo: $(cat "$out/tcpdump.log")"
  [ "${CI:-}" = true ] && exit 1
  exit 77
fi

# The sender with the wrong key: packets to port + 8 leave protected under another key.
(umask 077; head -c 30 /dev/urandom | base64 > "$out/wrong.key")
gst-launch-1.0 -q udpsrc port=$((port + 8)) caps=application/x-rtp ! \
  tisrtpenc key-file="$out/wrong.key" rekey-delay=0 ! udpsink host=127.0.0.1 port="$port" \
  > "$out/wrong.log" 2>&1 &
wpid=$!
pids="$pids $wpid"

# 1. The main job, as a new user runs it, and the attacks once site B decodes.
"$demo" --frames 90 --truth --no-window --fidelity-every 0 --port "$port" --out "$out/demo" \
  --rekey-delay 300 \
  > "$out/demo.log" 2>&1 &
dpid=$!
pids="$pids $dpid"
wait_line "$out/demo.log" "frames/s (" "$dpid" 120 ||
  { cat "$out/demo.log"; fail "the main job decodes nothing"; }
python3 "$root/tests/faults/forging_sender.py" "$out/wire.pcap" "$port" $((port + 8)) \
  --clear 40 --forge 40 --replay 40 > "$out/forger.log"
cat "$out/forger.log"
kill -HUP "$dpid"
status=0
wait "$dpid" || status=$?
kill "$wpid" 2> /dev/null || true  # the sender with the wrong key has sent its share
wait "$wpid" 2> /dev/null || true
pids="$tpid"
sed -n '/^summary/,$p' "$out/demo.log"
[ "$status" -eq 0 ] || { cat "$out/demo.log"; fail "the main job failed ($status)"; }
grep -q "site link: SRTP and SRTCP, AES_CM_128_HMAC_SHA1_80, with a fresh random key" "$out/demo.log" ||
  fail "the main job did not protect its link by default"
grep -q "site B decoded 90 (0 lost" "$out/demo.log" || fail "not all 90 frames decoded"
link=$(grep "  site link:" "$out/demo.log")
count() { echo "$link" | sed -n "s/.* \([0-9]*\) $1.*/\1/p"; }
stranger=$(sed -n 's/^clear [0-9]* ssrc \([0-9]*\)/\1/p' "$out/forger.log")
replays=$(sed -n 's/^replay \([0-9]*\)/\1/p' "$out/forger.log")
echo "counted: $(count unknown-sender) unknown-sender (40 sent), $(count forged) forged (40 sent)," \
  "$(count replayed) replayed ($replays sent), $(count malformed) malformed"
[ "$(count unknown-sender)" = 40 ] || fail "the clear packets were not all counted as unknown-sender"
[ "$(count forged)" = 40 ] || fail "the wrong key's packets were not all counted as forged"
[ "$(count replayed)" = "$replays" ] && [ "$replays" -gt 0 ] || fail "the replays were not all counted"
grep -q "ti-demo: SIGHUP: a new key for both sites" "$out/demo.log" || fail "no SIGHUP seen"
[ "$(count "key roll-over")" = 1 ] || fail "no key roll-over after the SIGHUP"

# 2. The control: the same stream in the clear.
TI_INSECURE=1 "$root/pipelines/site-sender.sh" 127.0.0.1 "$cport" 15 > "$out/clear.log" 2>&1 ||
  { cat "$out/clear.log"; fail "the clear sender failed"; }
sleep 1
kill "$tpid"
wait "$tpid" 2> /dev/null || true
pids=""
set -- $(python3 "$pcap" "$out/wire.pcap" "$port" TISK pelvis --not-ssrc "$stranger")
echo "on the wire, the protected link: $1 packets, $2 with TISK, $3 with pelvis"
[ "$1" -gt 100 ] || fail "too few packets captured on the protected link"
[ "$2" -eq 0 ] && [ "$3" -eq 0 ] || fail "plaintext of the bitstream on the protected link"
set -- $(python3 "$pcap" "$out/wire.pcap" "$cport" TISK pelvis)
echo "on the wire, the link in the clear: $1 packets, $2 with TISK, $3 with pelvis"
[ "$2" -gt 0 ] && [ "$3" -gt 0 ] || fail "the control shows no plaintext: the check cannot fail"

# 3. A key file others can read.
cp "$out/wrong.key" "$out/open.key"
chmod 644 "$out/open.key"
if "$demo" --frames 1 --key-file "$out/open.key" --no-window --out "$out/refused" \
  > "$out/refused.log" 2>&1; then
  fail "ti-demo took a key file others can read"
fi
grep "open.key: the key file is open to others (mode 0644)" "$out/refused.log" ||
  { cat "$out/refused.log"; fail "ti-demo's refusal does not name the file and the problem"; }
echo "ok"
