#!/bin/sh
# The cost of SRT with a passphrase on the cluster link against plain TCP: 12 cluster senders
# (pipelines/cluster-sender.sh --truth) and the fusion receiver on 127.0.0.1, RUNS times each way.
# Prints per run the receiver's wall time and the CPU time (user + system, /usr/bin/time) of the
# receiver and of the 12 senders together, then the medians. The senders are paced to 15 frames/s
# by their sinks, so the wall time is mostly that pacing.
# Usage: tests/bench/srt_link_cost.sh SOURCE_ROOT [RUNS] [FRAMES]   (GST_PLUGIN_PATH set)
set -eu
root=$1
runs=${2:-3}
frames=${3:-60}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
(umask 077; head -c 30 /dev/urandom | base64 >"$out/link.pass")
base=$((24000 + ($$ % 300) * 20))
cpu() { awk '{ split($0, t, "+"); s += t[1] + t[2] } END { printf "%.2f", s }' "$@"; }
run() {  # $1: tcp or srt
  link=
  [ "$1" = srt ] && link="--passphrase-file $out/link.pass"
  rm -f "$out"/s-*.time
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  /usr/bin/time -f %U+%S -o "$out/r.time" "$root/pipelines/fusion-receiver.sh" --base-port "$base" \
    --out "$out/clouds" $link >"$out/r.log" 2>&1 &
  receiver=$!
  sleep 3
  for c in $(seq 0 11); do
    # shellcheck disable=SC2086
    /usr/bin/time -f %U+%S -o "$out/s-$c.time" "$root/pipelines/cluster-sender.sh" "$c" --truth \
      --frames "$frames" --base-port "$base" $link >"$out/s-$c.log" 2>&1 &
  done
  wait "$receiver" || { cat "$out/r.log"; exit 1; }
  wait
  end=$(date +%s.%N)
  n=$(ls "$out/clouds" | wc -l)
  echo "$1 $(echo "$end - $start - 3" | bc) $(cpu "$out/r.time") $(cpu "$out"/s-*.time) $n"
}
echo "transport wall_s receiver_cpu_s senders_cpu_s clouds"
for i in $(seq 1 "$runs"); do run tcp; run srt; done | tee "$out/all"
for t in tcp srt; do
  grep "^$t " "$out/all" | awk -v t="$t" '{ w[NR] = $2; r[NR] = $3; s[NR] = $4 }
    function med(a, n,  i, j, x) { for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++)
      if (a[j] < a[i]) { x = a[i]; a[i] = a[j]; a[j] = x } return a[int((n + 1) / 2)] }
    END { printf "median %s: wall %.2f s, receiver CPU %.2f s, senders CPU %.2f s\n", t,
      med(w, NR), med(r, NR), med(s, NR) }'
done
