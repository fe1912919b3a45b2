#!/bin/sh
# The site link's faults on 127.0.0.1 (docs/reliability.md, "Site link: restarts, loss,
# reordering"): pipelines/site-sender.sh sends through tests/faults/lossy_relay.py to
# pipelines/site-receiver.sh, both recording their coded frames (TI_RECORD).
#   1. a loss burst: 20 % of the RTP packets dropped for 1 s, then none;
#   2. 5 % of the packets reordered and 5 % duplicated;
#   3. site B restarted while site A sends (key frames only on request).
# Each begins once site B decodes (however long a loaded machine takes to start the sender).
# Checked: every frame the receiver decodes is byte for byte the sender's frame of that number
# (tests/faults/same_frames.py), decoding resumes after the burst and after the restart. Printed:
# the seconds from the burst's end to the next decoded frame, the longest pause, the frames lost,
# and the seconds from the restarted receiver's first key frame request to its first frame.
#
# Usage: tests/faults/link_faults.sh ROOT
set -eu
root=$1
out=$(mktemp -d)
. "$root/tests/common/site_key.sh"
port=$((40000 + ($$ % 1000) * 10))
relay_port=$((port + 100))
pids=""
trap 'for p in $pids; do kill "$p" 2>/dev/null || true; done; rm -rf "$out"' EXIT
faults="$root/tests/faults"
fail=0

# Seconds (from the process's start) of the receiver log $1's debug lines matching $2.
times_of() { sed 's/\x1b\[[0-9;]*m//g' "$1" | grep "$2" | awk '{split($1, t, ":"); printf "%.3f\n", t[1] * 3600 + t[2] * 60 + t[3]}'; }
field() { tr ' ' '\n' < "$1" | sed -n "s/^$2=//p"; }
# Frames decoded so far by the receiver that logs to $1 (0 before its log exists).
decoded() {
  n=$(grep -c "decoded frame" "$1" 2>/dev/null) || true
  echo "${n:-0}"
}
# Waits until the log $1 shows more than $2 decoded frames, for at most $3 s.
wait_decoded() {
  i=0
  while [ "$(decoded "$1")" -le "$2" ] && [ "$i" -lt $(($3 * 10)) ]; do
    sleep 0.1
    i=$((i + 1))
  done
  [ "$(decoded "$1")" -gt "$2" ]
}

relay() {  # OUTPUT OPTIONS...
  o=$1
  shift
  python3 "$faults/lossy_relay.py" "$relay_port" "$port" --seconds 600 "$@" > "$o" &
  lpid=$!
  pids="$pids $lpid"
}
receiver() {  # LOG RECORD
  TI_SINK=fakesink TI_RECORD=$2 GST_DEBUG=rtptiskelguard:4,rtptiskeldepay:4,tiskeldec:5 \
    "$root/pipelines/site-receiver.sh" 127.0.0.1 "$port" > "$1" 2>&1 &
  rpid=$!
  pids="$pids $rpid"
}
sender() {  # RECORD [KEY_INTERVAL]
  TI_RECORD=$1 TI_KEY_INTERVAL=${2:-150} \
    "$root/pipelines/site-sender.sh" 127.0.0.1 "$relay_port" 100000 > "$out/send.log" 2>&1 &
  spid=$!
  pids="$pids $spid"
}
# Ends a gst-launch process as Ctrl-C would (its recording complete), killing it after 20 s.
stop() {
  for p in "$@"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "$@"; do
    i=0
    while kill -0 "$p" 2>/dev/null && [ "$i" -lt 200 ]; do
      sleep 0.1
      i=$((i + 1))
    done
    kill "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
}
stop_relay() {
  kill -TERM "$lpid" 2>/dev/null || true
  wait "$lpid" || true
}
started() {
  wait_decoded "$1" 5 120 && return
  echo "FAIL: nothing decoded"
  tail -n 5 "$out/send.log"
  echo "the receiver's warnings, errors and last lines ($1):"
  grep -a "WARNING\|ERROR\|Receiving from\|asking for" "$1" | sort | uniq -c | sort -rn | head -n 20
  tail -n 10 "$1"
  exit 1
}

# 1. A loss burst.
relay "$out/relay1" --burst=-1,1,0.2
receiver "$out/recv1.log" "$out/recv1.gdp"
sender "$out/sent1.gdp"
started "$out/recv1.log"
kill -USR1 "$lpid"
sleep 6
stop "$spid"
sleep 1
stop "$rpid"
stop_relay
python3 "$faults/same_frames.py" "$out/sent1.gdp" "$out/recv1.gdp" > "$out/same1" || fail=1
# The receiver's clock against the relay's: it takes the sender with the relay's first packets.
offset=$(awk -v f="$(field "$out/relay1" first)" -v t="$(times_of "$out/recv1.log" "Receiving from SSRC" | head -1)" 'BEGIN {print f - t}')
end=$(field "$out/relay1" burst-end)
begin=$(field "$out/relay1" burst-start)
times_of "$out/recv1.log" "decoded frame" | awk -v o="$offset" -v b="$begin" -v e="$end" '
  { t = $1 + o; if (n++ && t - last > gap) gap = t - last; last = t
    if (t >= e && !after) after = t - e; if (t >= b && t < e) during++ }
  END { printf "loss burst (20 %% for 1 s): %d frames decoded during it, the next frame %.3f s after it, the longest pause %.3f s\n", during, after, gap }'
sed 's/^/  /' "$out/same1"
echo "  relay: $(sed 's/ first=.*//' "$out/relay1")"

# 2. Reordering and duplication.
relay "$out/relay2" --reorder 0.05 --duplicate 0.05
receiver "$out/recv2.log" "$out/recv2.gdp"
sender "$out/sent2.gdp"
started "$out/recv2.log"
sleep 8
stop "$spid"
sleep 1
stop "$rpid"
stop_relay
if python3 "$faults/same_frames.py" "$out/sent2.gdp" "$out/recv2.gdp" > "$out/same2"; then
  echo "reordering and duplication (5 % each): $(cat "$out/same2")"
else
  echo "FAIL: reordering and duplication (5 % each): $(cat "$out/same2")"
  fail=1
fi
echo "  relay: $(sed 's/ first=.*//' "$out/relay2")"

# 3. Site B restarts; site A makes key frames only when asked (a key frame interval of 1000).
relay "$out/relay3"
receiver "$out/recv3a.log" "$out/recv3a.gdp"
sender "$out/sent3.gdp" 1000
started "$out/recv3a.log"
sleep 2
stop "$rpid"
receiver "$out/recv3b.log" "$out/recv3b.gdp"
wait_decoded "$out/recv3b.log" 5 60 || true
stop "$spid"
sleep 1
stop "$rpid"
stop_relay
asked=$(times_of "$out/recv3b.log" "asking for a key frame" | head -1)
first=$(times_of "$out/recv3b.log" "decoded frame" | head -1)
if [ -n "$asked" ] && [ -n "$first" ]; then
  echo "site B restarted: its first frame $(awk -v a="$asked" -v b="$first" 'BEGIN {printf "%.3f", b - a}') s after its first key frame request"
else
  echo "FAIL: the restarted site B decoded nothing (request at ${asked:-none})"
  fail=1
fi
python3 "$faults/same_frames.py" "$out/sent3.gdp" "$out/recv3b.gdp" > "$out/same3" || fail=1
sed 's/^/  /' "$out/same3"
exit $fail
