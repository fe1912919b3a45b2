#!/bin/sh
# Twelve live studio sources (a triggered rig, ground-truth depth) fused by tifuse, as
# docs/reliability.md ("Capture instants") measures them: per run, the clouds, the instants given
# more than once (clouds sharing a PTS), the clouds off the sources' frame grid (n / 15 s), the
# clouds with all 12 clusters, the cluster frames absent from the clouds, and tifuse's late and
# unmatched cluster frames (dropped); then the medians over the runs. The frames a source that
# fell more than 5 s behind skipped are absent too (their source then gives frames of later
# instants: a loaded machine can give more than FRAMES clouds, each instant still once).
#
# Usage: tests/bench/capture_instants.sh [RUNS] [FRAMES] [LOAD] [SKEW] [LATENCY]
#   RUNS    runs (default 5)
#   FRAMES  frames per source (default 90: 6 s at 15 frames/s)
#   LOAD    busy loops (sh 'while :; do :; done') kept running during each run, as other work
#           on the machine (default 0); they are ended after every run
#   SKEW    "skew": four of the twelve sources' clocks are off (clock-offset and clock-skew,
#           from 25 ms ahead to 20 ms behind, up to 1 % fast or slow); default: none
#   LATENCY tifuse's latency property, in ns: how much longer it waits for a late cluster
#           (default 0)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins). Needs gst-launch-1.0 and awk.
# CAPTURE_INSTANTS_LOGS=DIR keeps each run's tifuse log there (DIR/run-N.log).
set -eu
runs=${1:-5}
frames=${2:-90}
load=${3:-0}
skew=${4:-}
latency=${5:-0}
work=$(mktemp -d)
loops=
stop_loops() {
  for p in $loops; do kill "$p" 2>/dev/null || true; done
  for p in $loops; do wait "$p" 2>/dev/null || true; done
  loops=
}
trap 'stop_loops; rm -rf "$work"' EXIT
trap 'exit 1' INT TERM HUP

skew_of() {
  [ "$skew" = skew ] || return 0
  case $1 in
    1) echo "clock-offset=25000000" ;;
    4) echo "clock-offset=-20000000 clock-skew=-2000" ;;
    7) echo "clock-skew=10000" ;;
    10) echo "clock-skew=-10000 clock-offset=10000000" ;;
  esac
}

src=""
for n in $(seq 0 11); do
  src="$src tistudiosrc cluster=$n output=rgbd num-buffers=$frames is-live=true $(skew_of "$n") ! queue ! f.sink_$n"
done

echo "run clouds twice off-grid complete absent late unmatched load-average"
r=1
while [ "$r" -le "$runs" ]; do
  i=0
  while [ "$i" -lt "$load" ]; do
    sh -c 'while :; do :; done' &
    loops="$loops $!"
    i=$((i + 1))
  done
  # shellcheck disable=SC2086
  GST_DEBUG=tifuse:6 GST_DEBUG_NO_COLOR=1 gst-launch-1.0 -q tifuse name=f latency="$latency" ! fakesink $src \
    >"$work/log" 2>&1 || { echo "run $r failed:"; tail -5 "$work/log"; exit 1; }
  avg=$(cut -d' ' -f1 /proc/loadavg)
  if [ -n "${CAPTURE_INSTANTS_LOGS:-}" ]; then
    mkdir -p "$CAPTURE_INSTANTS_LOGS"
    cp "$work/log" "$CAPTURE_INSTANTS_LOGS/run-$r.log"
  fi
  stop_loops
  # "frame at 0:00:01.066666666: 12 clusters, ..." per cloud; "Fusing without" warnings are not
  # counted: tifuse's stats are not printed by gst-launch, so missing, late and unmatched frames
  # are counted from its debug lines ("dropping a frame at ...: late" or "...: no capture
  # instant") and from the clouds' cluster counts.
  awk -v run="$r" -v avg="$avg" '
    /fuse_frame.*frame at / {
      t = $0; sub(/.*frame at /, "", t); pts = t; sub(/:  *[0-9]+ clusters.*/, "", pts)
      c = t; sub(/.*: /, "", c); sub(/ clusters.*/, "", c)
      clouds++; seen[pts]++; if (seen[pts] == 2) twice++
      split(pts, hms, ":"); split(hms[3], sec, ".")
      ns = ((hms[1] * 60 + hms[2]) * 60 + sec[1]) * 1e9 + sec[2]
      k = int(ns * 15 / 1e9 + 0.5); if (ns != int(k * 1e9 / 15)) offgrid++
      if (c + 0 == 12) complete++
      absent += 12 - c
    }
    /dropping a frame at .*: late/ { late++ }
    /dropping a frame at .*: no capture instant/ { unmatched++ }
    END {
      printf "%d %d %d %d %d %d %d %d %s\n", run, clouds, twice, offgrid, complete, absent, late,
        unmatched, avg
    }
  ' "$work/log" | tee -a "$work/runs"
  r=$((r + 1))
done
awk '
  { for (i = 2; i <= 8; i++) v[i, NR] = $i; n = NR }
  END {
    printf "median"
    for (i = 2; i <= 8; i++) {
      for (a = 1; a <= n; a++) s[a] = v[i, a]
      for (a = 1; a <= n; a++) for (b = a + 1; b <= n; b++) if (s[b] < s[a]) { t = s[a]; s[a] = s[b]; s[b] = t }
      printf " %s", (n % 2) ? s[(n + 1) / 2] : (s[n / 2] + s[n / 2 + 1]) / 2
    }
    printf "\n"
  }
' "$work/runs"
