#!/bin/sh
# How long the sender scripts take from their last frame to their exit, with and without a
# receiver listening (docs/reliability.md, "Ending and long runs"; the target is 5 s):
#   site-alone         pipelines/site-sender.sh, nothing listening
#   site-received      pipelines/site-sender.sh to pipelines/site-receiver.sh
#   cluster-received   pipelines/cluster-sender.sh --truth to a TCP receiver (gdpdepay ! fakesink)
#   cluster-alone      pipelines/cluster-sender.sh --truth, nothing listening: it cannot connect,
#                      and must fail at once (the seconds are then from its start)
# The last frame is the encoder's log line of it (tiskelenc's last frame, tirgbdenc's last),
# stamped by GStreamer's debug clock, which starts in the process a little after this script
# starts it: the seconds are an upper bound. A sender still running LIMIT seconds after its last
# frame (or that never sends it) is stopped and counted as a failure.
#
# Usage: scripts/ending-times.sh [--runs N] [--frames F] [--limit S] [--port P] [CASE...]
#   --runs N    runs of each case (default 5); the median is printed
#   --frames F  frames each sender sends (default 45: 3 s at 15 frames/s)
#   --limit S   seconds after the last frame before a sender counts as hanging (default 30)
#   --port P    the first port (default 26000; P..P+5 and P+100..P+111 are used)
#   CASE        some of the cases above (default: all four)
# Run from anywhere; GST_PLUGIN_PATH defaults to the build tree's plugin. Exit status 0 when every
# run ended as it should within the limit.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
runs=5
frames=45
limit=30
port=26000
while [ $# -gt 0 ]; do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --limit) limit=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    --*) sed -n '/^# Usage/,/^# Run from/p' "$0" >&2; exit 2 ;;
    *) break ;;
  esac
done
cases=${*:-site-alone site-received cluster-received cluster-alone}
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$root/build/plugins}"
export GST_DEBUG_NO_COLOR=1
tmp=$(mktemp -d)
# The site link's key (pipelines/site-key.sh): the caller's TI_KEY_FILE, or a fresh one here.
if [ -z "${TI_KEY_FILE:-}" ] && [ "${TI_INSECURE:-0}" != 1 ]; then
  (umask 077; head -c 30 /dev/urandom | base64 > "$tmp/site.key")
  export TI_KEY_FILE="$tmp/site.key"
fi
sender=""
receiver=""
watchdog=""
# shellcheck disable=SC2317 # run by the trap
cleanup() {
  for p in $watchdog $sender $receiver; do kill "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

now() { date +%s.%N; }
# The debug clock's time (s) of the last line of the log matching PATTERN; empty when none.
last_stamp() {
  grep -a "$2" "$1" | tail -n 1 | awk '{ split($1, t, ":"); if (NF) printf "%.3f", t[1] * 3600 + t[2] * 60 + t[3] }'
}

# One run (in this shell, so that the trap can stop what it starts): starts the sender (its
# command in "$@"), with its log in $tmp/send.log, stops it LIMIT s after a line matching $last
# appears (or after $give_up s without one), and prints "SECONDS STATUS" (SECONDS from the last frame, or from the start when there was none; STATUS
# "hung" when it had to be stopped).
run_sender() {
  : > "$tmp/send.log"
  started=$(now)
  "$@" > "$tmp/send.log" 2>&1 &
  sender=$!
  (
    waited=0
    while ! grep -aq "$last" "$tmp/send.log" && [ "$waited" -lt "$give_up" ]; do
      sleep 1
      waited=$((waited + 1))
    done
    sleep "$limit"
    touch "$tmp/stopped"
    kill "$sender" 2>/dev/null
  ) &
  watchdog=$!
  status=0
  wait "$sender" || status=$?
  ended=$(now)
  kill "$watchdog" 2>/dev/null || true
  wait "$watchdog" 2>/dev/null || true
  sender=""
  watchdog=""
  if [ -e "$tmp/stopped" ]; then
    rm -f "$tmp/stopped"
    status=hung
  fi
  stamp=$(last_stamp "$tmp/send.log" "$last")
  awk -v s="$started" -v e="$ended" -v t="${stamp:-0}" -v st="$status" \
    'BEGIN { printf "%.2f %s\n", e - s - t, st }'
}

failures=0
for c in $cases; do
  results=""
  i=1
  while [ "$i" -le "$runs" ]; do
    case $c in
      site-alone|site-received)
        if [ "$c" = site-received ]; then
          TI_SINK=fakesink "$root/pipelines/site-receiver.sh" 127.0.0.1 "$port" \
            > "$tmp/recv.log" 2>&1 &
          receiver=$!
          sleep 1
        fi
        last="tiskelenc.*frame $((frames - 1)) ("
        give_up=$((frames / 15 + 120))
        set -- "$root/pipelines/site-sender.sh" 127.0.0.1 "$port" "$frames"
        GST_DEBUG=tiskelenc:6
        export GST_DEBUG
        run_sender "$@" > "$tmp/result"
        unset GST_DEBUG
        expect=0
        ;;
      cluster-received|cluster-alone)
        if [ "$c" = cluster-received ]; then
          gst-launch-1.0 -q tcpserversrc host=127.0.0.1 port=$((port + 100)) ! gdpdepay ! \
            fakesink > "$tmp/recv.log" 2>&1 &
          receiver=$!
          sleep 1
          last="tirgbdenc.*frame "
          give_up=$((frames / 15 + 120))
          expect=0
        else
          last="no frame is sent"
          give_up=0
          expect=nonzero
        fi
        set -- "$root/pipelines/cluster-sender.sh" 0 --truth --frames "$frames" \
          --base-port $((port + 100))
        GST_DEBUG=tirgbdenc:6
        export GST_DEBUG
        run_sender "$@" > "$tmp/result"
        unset GST_DEBUG
        ;;
      *) echo "ending-times: no case '$c'" >&2; exit 2 ;;
    esac
    if [ -n "$receiver" ]; then
      kill -INT "$receiver" 2>/dev/null || true
      wait "$receiver" 2>/dev/null || true
      receiver=""
    fi
    r=$(cat "$tmp/result")
    seconds=${r% *}
    status=${r#* }
    ok=1
    case $expect:$status in
      *:hung) ok=0 ;;
      0:0) ;;
      nonzero:0|0:*) ok=0 ;;
    esac
    if [ "$ok" = 1 ] && [ "$expect" = nonzero ]; then
      echo "$c run $i: ended ${seconds} s after its start (exit status $status: nothing to connect to)"
    elif [ "$ok" = 1 ]; then
      echo "$c run $i: ended ${seconds} s after its last frame (exit status $status)"
    else
      echo "$c run $i: FAILED (exit status $status, ${seconds} s after its last frame); its log:"
      tail -n 20 "$tmp/send.log"
      failures=$((failures + 1))
    fi
    results="$results $seconds"
    i=$((i + 1))
  done
  # shellcheck disable=SC2086 # a list of numbers
  median=$(printf '%s\n' $results | sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }')
  from="the last frame"
  [ "$expect" = nonzero ] && from="the start"
  echo "$c: median ${median} s from $from to the exit over $runs runs (all:$results)"
done
[ "$failures" = 0 ]
