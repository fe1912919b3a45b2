#!/bin/sh
# Faults on the site link, on 127.0.0.1 (docs/reliability.md): pipelines/site-receiver.sh keeps
# running while
#   1. pipelines/site-sender.sh sends, and a hostile sender (tests/faults/hostile_sender.py) sends
#      each of its kinds of bad traffic at RATE packets/s for SECONDS;
#   2. the sender is killed and started again (a new SSRC, a new stream);
#   3. a hostile sender holds the port (well-formed packets of its own SSRC) when the real sender
#      starts.
# Checked: the receiver never exits; it decodes during every attack, or again soon after it; it
# decodes the restarted sender; its resident memory grows by at most 10 MB over an attack. The
# figures (seconds to decode again, memory growth, frames decoded during each attack) are printed.
#
# LINK is srtp (the default: the link protected with SRTP, so that tisrtpdec drops the hostile
# traffic before the guard sees it) or clear (TI_INSECURE=1: the guard alone).
#
# Usage: tests/faults/site_faults.sh ROOT [SECONDS] [RATE] [LINK]   (defaults 3, 2000 and srtp)
set -eu
root=$1
seconds=${2:-3}
rate=${3:-2000}
link=${4:-srtp}
case $link in
  srtp) ;;
  clear) TI_INSECURE=1; export TI_INSECURE ;;
  *) echo "LINK is srtp or clear, not $link"; exit 2 ;;
esac
out=$(mktemp -d)
. "$root/tests/common/site_key.sh"
port=$((30000 + ($$ % 1000) * 10))
spid=""
rpid=""
trap '[ -n "$spid" ] && kill "$spid" 2>/dev/null; [ -n "$rpid" ] && kill "$rpid" 2>/dev/null; rm -rf "$out"' EXIT
hostile="$root/tests/faults/hostile_sender.py"
fail=0

cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }
warnings() {
  n=$(grep -c "^WARNING: from element" "$out/recv.log" 2>/dev/null) || true
  echo "${n:-0}"
}
rss_kb() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$1/status"; }
decoded() {
  n=$(grep -c "decoded frame" "$out/recv.log" 2>/dev/null) || true
  echo "${n:-0}"
}
# Seconds (from the receiver's start) of the debug lines matching $1.
times_of() { sed 's/\x1b\[[0-9;]*m//g' "$out/recv.log" | grep "$1" | awk '{split($1, t, ":"); print t[1] * 3600 + t[2] * 60 + t[3]}'; }
now_s() { awk '{print $1}' /proc/uptime; }
alive() {
  if ! kill -0 "$rpid" 2>/dev/null; then
    echo "FAIL: the receiver exited ($1)"
    tail -20 "$out/recv.log"
    exit 1
  fi
}
start_sender() {
  "$root/pipelines/site-sender.sh" 127.0.0.1 "$port" 100000 > "$out/send.log" 2>&1 &
  spid=$!
}
stop_sender() {
  kill "$spid" 2>/dev/null || true
  wait "$spid" 2>/dev/null || true
  spid=""
}
# Waits up to $1 s for the decoded count to pass $2; prints the seconds it took, or "never".
wait_decoding() {
  t0=$(now_s)
  while :; do
    [ "$(decoded)" -gt "$2" ] && { awk -v a="$t0" -v b="$(now_s)" 'BEGIN {printf "%.2f\n", b - a}'; return; }
    awk -v a="$t0" -v b="$(now_s)" -v m="$1" 'BEGIN {exit !(b - a > m)}' && { echo never; return; }
    sleep 0.05
  done
}

TI_SINK=fakesink GST_DEBUG=rtptiskelguard:4,rtptiskeldepay:4,tiskeldec:5 \
  "$root/pipelines/site-receiver.sh" 127.0.0.1 "$port" > "$out/recv.log" 2>&1 &
rpid=$!
start_sender
[ "$(wait_decoding 30 0)" != never ] || { echo "FAIL: nothing decoded"; tail -20 "$out/send.log" "$out/recv.log"; exit 1; }
echo "receiver decoding; resident memory $(rss_kb "$rpid") kB"

# Resident memory is sampled every second; the decoded clouds make it swing by several MB on its
# own, so each attack's figure is its highest sample less the highest of a time without attack.
sample_max() {  # SECONDS: the highest resident memory over that time, sampled every second
  m=0
  i=0
  while [ "$i" -lt "$1" ]; do
    sleep 1
    v=$(rss_kb "$rpid")
    [ "$v" -gt "$m" ] && m=$v
    i=$((i + 1))
  done
  echo "$m"
}

# 0. Warming up (twice SECONDS), then no attack for SECONDS: the receiver's own peak.
sleep $((2 * seconds))
before=$(decoded)
control=$(sample_max "$seconds")
echo "no attack ($seconds s, after $((2 * seconds)) s of warming up): $(($(decoded) - before)) frames decoded, resident memory at most ${control} kB"

# 1. Each attack while the sender sends.
for mode in random random-payload fragments endless corrupt-key new-ssrc rtcp-flood; do
  before=$(decoded)
  cpu_before=$(cpu_ticks "$rpid")
  warned=$(warnings)
  python3 "$hostile" "$mode" "$port" --rate "$rate" --seconds "$seconds" > /dev/null &
  hpid=$!
  peak=$(sample_max "$seconds")
  wait "$hpid"
  alive "$mode"
  during=$(($(decoded) - before))
  again=$(wait_decoding 5 "$(decoded)")
  growth=$((peak - control))
  cpu=$(awk -v a="$cpu_before" -v b="$(cpu_ticks "$rpid")" -v t="$(getconf CLK_TCK)" -v s="$seconds" 'BEGIN {printf "%.0f", 100 * (b - a) / t / s}')
  echo "attack $mode ($rate packets/s, $seconds s): $during frames decoded during it, the next ${again} s after it, resident memory at most ${peak} kB (${growth} kB over the peak without attack), receiver CPU ${cpu} %, $(($(warnings) - warned)) bus warnings"
  [ "$during" -gt 0 ] || [ "$again" != never ] || { echo "FAIL: no frame decoded during or after it"; fail=1; }
  [ "$growth" -le 10240 ] || { echo "FAIL: memory grew by more than 10 MB"; fail=1; }
done
echo "receiver resident memory: at most ${control} kB without attack, $(rss_kb "$rpid") kB after the attacks"

# 2. The sender restarts.
stop_sender
sleep 1
before=$(decoded)
start_sender
took=$(wait_decoding 30 "$before")
alive restart
taken=$(times_of "Receiving from SSRC" | tail -1)
first=$(times_of "decoded frame" | tail -n +"$((before + 1))" | head -1)
echo "sender restarted: decoding again $(awk -v a="$taken" -v b="$first" 'BEGIN {printf "%.3f", b - a}') s after its stream's first packets (${took} s after it was started)"
[ "$took" != never ] || fail=1

# 3. A hostile sender holds the port when the sender starts: the sender is taken after it.
stop_sender
sleep 1
python3 "$hostile" fragments "$port" --rate "$rate" --seconds "$seconds" > /dev/null &
hpid=$!
sleep 0.5
before=$(decoded)
start_sender
wait "$hpid"
ended=$(now_s)
took=$(wait_decoding 30 "$before")
alive "port held"
echo "sender started while the port was held: decoding $took s after the attack ended"
[ "$took" != never ] || fail=1
stop_sender

guard=$(sed 's/\x1b\[[0-9;]*m//g' "$out/recv.log" | grep -c "WARNING: from element.*TiRtpSkelGuard" || true)
srtp=$(sed 's/\x1b\[[0-9;]*m//g' "$out/recv.log" | grep -c "WARNING: from element.*TiSrtpDec" || true)
echo "$link link: guard warnings on the bus: $guard, SRTP receiver warnings: $srtp over the run"
if [ "$link" = srtp ] && [ "$srtp" -eq 0 ]; then
  echo "FAIL: the SRTP receiver reported no dropped packet under attack"
  fail=1
fi
exit $fail
