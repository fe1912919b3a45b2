#!/bin/sh
# The main job's soak: ti-demo for a long run (--truth, at up to 15 frames/s), site B's and site
# A's resident memory sampled from /proc every INTERVAL seconds, and a verdict on each target
# (docs/reliability.md, "Ending and long runs"):
#   - resident memory grows by less than 5 MB after the first minute (every queue bounded): the
#     growth of a straight line fitted to the samples from 60 s to the last frame, over their span
#     (the frames in flight make single samples swing by tens of MB),
#   - no frame lost (the link is loss-free),
#   - latency at the end within 10 % of the start (medians of the per-second medians over the
#     minute after the first 10 s of frames and over the last minute),
#   - the summary within 5 s of the last frame.
# It is a measurement, not a test: it takes as long as it is told.
#
# Usage: scripts/soak.sh [--minutes M | --frames N] [--load K] [--interval S] [--port P]
#                        [--out DIR] [-- TI-DEMO-OPTIONS...]
#        scripts/soak.sh --report DIR
#   --minutes M   about M minutes of running (default 30): as many frames as the machine makes in
#                 that time, at most 15 a second; a first short run (60 frames, with the same load
#                 and options) measures its rate
#   --frames N    or exactly N frames, however long they take
#   --load K      K busy loops beside it for the whole run, to make the machine too slow for
#                 15 frames/s (default 0)
#   --interval S  seconds between memory samples (default 10)
#   --port P      ti-demo's ports P..P+10 (default 25400)
#   --out DIR     the run's files: ti-demo.log, rss.tsv, ti-demo's output (default
#                 build/soak-output)
#   --report DIR  no run: the verdicts of the run whose files are in DIR
#   after --       more ti-demo options (e.g. --width 640); --truth --no-window --keep-clouds 150
#                 are always given
# Run after ./scripts/build.sh (from anywhere: it works in the repository's root, DIR relative
# to it). Exit status 0 when every target holds.
set -eu
cd "$(dirname "$0")/.."
minutes=30
frames=""
load=0
interval=10
port=25400
out=build/soak-output
report=""
usage() { sed -n '/^# Usage/,/^# Run after/p' "$0" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case $1 in
    --minutes) minutes=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --load) load=$2; shift 2 ;;
    --interval) interval=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --report) report=$2; shift 2 ;;
    --) shift; break ;;
    *) usage ;;
  esac
done
[ -n "$report" ] && out=$report
log=$out/ti-demo.log
rss=$out/rss.tsv
if [ -z "$report" ]; then
demo=build/pipelines/ti-demo
[ -x "$demo" ] || { echo "soak: no $demo (run ./scripts/build.sh first)" >&2; exit 2; }
export GST_PLUGIN_PATH="$PWD/build/plugins"
mkdir -p "$out"

spinners=""
demo_pid=""
# shellcheck disable=SC2317 # run by the trap
cleanup() {
  for p in $spinners; do kill "$p" 2>/dev/null || true; done
  if [ -n "$demo_pid" ]; then kill "$demo_pid" 2>/dev/null || true; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
i=0
while [ "$i" -lt "$load" ]; do
  sh -c 'while :; do :; done' &
  spinners="$spinners $!"
  i=$((i + 1))
done

if [ -z "$frames" ]; then
  # The machine's rate, with the load and options of the run: site A's frames a second over a
  # first short run ("site A: 60 clouds from 12 clusters in 41.2 s (1.7 frames/s ...").
  echo "soak: measuring this machine's rate (ti-demo --truth --frames 60, $load busy loops)"
  "$demo" --truth --frames 60 --no-window --keep-clouds 10 --port "$port" --out "$out/probe" "$@" \
    > "$out/probe.log" 2>&1 || { cat "$out/probe.log" >&2; echo "soak: the first short run failed" >&2; exit 1; }
  rate=$(sed -n 's/^site A: [0-9]* clouds from [0-9]* clusters in [0-9.]* s (\([0-9.]*\) frames\/s.*/\1/p' "$out/probe.log")
  [ -n "$rate" ] || { echo "soak: no rate in $out/probe.log" >&2; exit 1; }
  frames=$(awk -v m="$minutes" -v r="$rate" 'BEGIN { r = r > 15 ? 15 : r; f = int(m * 60 * r + 0.5); print (f > 150 ? f : 150) }')
  echo "soak: $rate frames/s: $frames frames for about $minutes minutes"
fi
echo "soak: ti-demo --truth --frames $frames ($(awk -v f="$frames" 'BEGIN { printf "%.1f", f / 900 }') min at 15 frames/s), $load busy loops, memory every $interval s; files in $out"
start=$(date +%s.%N)
"$demo" --truth --frames "$frames" --no-window --keep-clouds 150 --port "$port" \
  --out "$out/run" "$@" > "$log" 2>&1 &
demo_pid=$!

# Resident memory (VmRSS, kB) of site B (ti-demo) and site A (its child) until site B exits.
rss_kb() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status" 2>/dev/null || true; }
printf 't_s\tsite_b_kb\tsite_a_kb\n' > "$rss"
while kill -0 "$demo_pid" 2>/dev/null; do
  a_pid=$(pgrep -P "$demo_pid" 2>/dev/null | head -n 1 || true)
  b_kb=$(rss_kb "$demo_pid")
  a_kb=""
  [ -n "$a_pid" ] && a_kb=$(rss_kb "$a_pid")
  t=$(awk -v s="$start" -v n="$(date +%s.%N)" 'BEGIN { printf "%.0f", n - s }')
  [ -n "$b_kb" ] && printf '%s\t%s\t%s\n' "$t" "$b_kb" "${a_kb:--}" >> "$rss"
  sleep "$interval"
done
status=0
wait "$demo_pid" || status=$?
demo_pid=""
end=$(date +%s.%N)
for p in $spinners; do kill "$p" 2>/dev/null || true; done
spinners=""

seconds=$(awk -v s="$start" -v e="$end" 'BEGIN { printf "%.0f", e - s }')
printf 'frames=%s\nstatus=%s\nseconds=%s\nload=%s\n' "$frames" "$status" "$seconds" "$load" > "$out/run.info"
fi

# The verdicts, from the run's files.
# shellcheck disable=SC1091 # written above, or by the run being reported
. "$out/run.info"
echo "soak: ti-demo --truth --frames $frames with $load busy loops exited with status $status after $seconds s"
grep -E '^(summary|  (measured|latency|end|stream):)|^site A: [0-9]+ clouds' "$log" || true
verdicts=0
verdict() {  # NAME OK(0/1) TEXT
  if [ "$2" = 1 ]; then echo "  PASS $1: $3"; else echo "  FAIL $1: $3"; verdicts=1; fi
}
echo "soak: verdicts"
# Memory: the growth of the straight line fitted to the samples from 60 s to the last frame (the
# last per-second line with a latency; site A then stops its pipeline), over their span.
sed -n 's/^ *\([0-9]*\) s: .* latency \([0-9]*\) ms (max.*/\1 \2/p' "$log" > "$out/latency.txt"
last_t=$(awk 'END { print $1 + 0 }' "$out/latency.txt")
for col in 2 3; do
  name=$([ "$col" = 2 ] && echo "site B" || echo "site A")
  line=$(awk -F '\t' -v c="$col" -v tmax="$last_t" 'NR > 1 && $1 >= 60 && $1 <= tmax && $c != "-" {
      n++; x = $1; y = $c / 1024; sx += x; sy += y; sxx += x * x; sxy += x * y
      if (n == 1) { t0 = x; y0 = y; lo = y; hi = y }
      if (y < lo) lo = y
      if (y > hi) hi = y
      t1 = x; y1 = y }
    END {
      if (n < 3 || t1 == t0) { print "none"; exit }
      slope = (n * sxy - sx * sy) / (n * sxx - sx * sx)
      printf "%.2f %.1f %.1f %.1f %.1f %d %d %d\n", slope * (t1 - t0), y0, y1, lo, hi, t0, t1, n }' "$rss")
  if [ "$line" = none ]; then
    verdict "$name memory" 0 "too few samples after the first minute"
    continue
  fi
  # shellcheck disable=SC2086 # eight numbers
  set -- $line
  verdict "$name memory" "$(awk -v g="$1" 'BEGIN { print (g < 5) ? 1 : 0 }')" \
    "grew $1 MB from $6 s to $7 s (fitted to $8 samples: $2 MB first, $3 MB last, $4..$5 MB; target < 5)"
done
# Frames lost on the loss-free link.
lost=$(sed -n 's/^summary: .*site B decoded [0-9]* (\([0-9]*\) lost.*/\1/p' "$log")
coded=$(sed -n 's/^summary: site A coded \([0-9]*\) frames.*/\1/p' "$log")
verdict "frames lost" "$([ "${lost:-x}" = 0 ] && [ "${coded:-0}" = "$frames" ] && echo 1 || echo 0)" \
  "${lost:-?} of ${coded:-?} coded (of $frames)"
not_measured=$(sed -n 's/^  measured: .*; \([0-9]*\) left out.*/\1/p' "$log")
echo "  (left out of the measurement, the machine being too slow for it: ${not_measured:-0} frames)"
# Latency: the per-second lines' medians, the minute after the first 10 s of frames against the
# last minute.
median() { sort -n | awk '{ v[NR] = $1 } END { if (NR) print v[int((NR + 1) / 2)]; else print "" }'; }
first_t=$(awk 'NR == 1 { print $1 }' "$out/latency.txt")
lat_start=""
lat_end=""
if [ -n "$first_t" ]; then
  lat_start=$(awk -v f="$first_t" '$1 >= f + 10 && $1 < f + 70 { print $2 }' "$out/latency.txt" | median)
  lat_end=$(awk -v l="$last_t" '$1 > l - 60 { print $2 }' "$out/latency.txt" | median)
fi
if [ -z "$lat_start" ] || [ -z "$lat_end" ] || [ $((last_t - first_t)) -lt 130 ]; then
  verdict "latency" 0 "too few per-second latencies (the run must last a few minutes)"
else
  verdict "latency" "$(awk -v s="$lat_start" -v e="$lat_end" 'BEGIN { print (e <= 1.1 * s && e >= 0.9 * s) ? 1 : 0 }')" \
    "$lat_start ms at the start, $lat_end ms at the end (medians of the per-second medians of the minute after the first 10 s of frames and of the last minute; target within 10 %)"
fi
# The end: the summary's own figure.
ending=$(sed -n 's/^  end: this summary \([0-9.]*\) s after the last frame left the decoder.*/\1/p' "$log")
verdict "end" "$([ -n "$ending" ] && awk -v e="$ending" 'BEGIN { print (e < 5) ? 1 : 0 }' || echo 0)" \
  "the summary ${ending:-?} s after the last frame (target < 5 s)"
[ "$status" = 0 ] || verdicts=1
exit "$verdicts"
