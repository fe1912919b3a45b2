#!/bin/sh
# Distributed capture on 127.0.0.1, a cluster's sender killed and started again: the fusion
# receiver and 12 cluster senders as separate processes (pipelines/fusion-receiver.sh,
# pipelines/cluster-sender.sh, ground-truth depth). Sender 5 is killed (SIGKILL) once the
# receiver has written 30 clouds, started again once it has written 45, and sends 45 frames.
# Checks (behaviour only; the figures are printed, not judged):
# - the receiver ends by itself and writes one cloud per frame of the others, none twice;
# - after the kill, clouds come from the 11 others (fusion went on without the cluster);
# - after the restart, clouds have all 12 clusters again (fusion took it back).
# Prints the time from the restarted sender's start, and from its connection, to the first cloud
# with its cluster again (the cloud file's time), which docs/reliability.md quotes.
#
# Usage: tests/faults/sender_restart.sh SOURCE_ROOT [FRAMES]
#   FRAMES  performer frames of the 11 others (default 150; 10 empty-studio frames come first)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
root=$1
frames=${2:-150}
victim=5
base=$((20000 + ($$ % 600) * 20))  # 12 TCP ports of this run: below the ephemeral range, 20 apart per run
out=$(mktemp -d)
groups=
. "$root/tests/pipelines/cluster_rig.sh"


start_receiver
start_senders "$victim"
first=$endless

wait_clouds 30
kill -9 "-$first"
wait_clouds 45
# The receiver listens for the cluster again once the dead sender's stream has ended (the frames
# it had sent are fused first); a sender started before that is refused and would retry.
i=0
until listens "$victim"; do
  i=$((i + 1))
  [ "$i" -lt 300 ] || { echo "the receiver does not listen for cluster $victim again"; cat "$out/receiver.log"; exit 1; }
  sleep 0.1
done
# Started again: its frames count from 0 again, the empty studio skipped so that its first
# frame has points.
restart_ns=$(date +%s%N)
setsid "$root/pipelines/cluster-sender.sh" "$victim" --truth --frames 45 --empty-frames 0 \
  --base-port "$base" >"$out/sender-$victim-again.log" 2>&1 &
groups="$groups $!"
# When it is connected (state 01, ESTABLISHED, on the receiver's side of the port).
hex=$(printf '%04X' $((base + victim)))
i=0
until grep -q ":$hex [0-9A-F]*:[0-9A-F]* 01" /proc/net/tcp; do
  i=$((i + 1))
  [ "$i" -lt 3000 ] || { echo "the restarted sender does not connect"; cat "$out/sender-$victim-again.log"; exit 1; }
  sleep 0.01
done
connected_ns=$(date +%s%N)

# The receiver must end by itself (every sender ended or died).
i=0
while kill -0 "$receiver" 2>/dev/null; do
  i=$((i + 1))
  [ "$i" -lt 1200 ] || { echo "the receiver did not end: fusion stalled"; cat "$out/receiver.log"; exit 1; }
  sleep 0.1
done
wait "$receiver" || { echo "the receiver failed"; cat "$out/receiver.log"; exit 1; }
cat "$out/receiver.log"

python3 - "$out/dist" "$frames" "$victim" "$restart_ns" "$connected_ns" <<'PY'
import os, sys
out, frames, victim = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
restart_ns, connected_ns = int(sys.argv[4]), int(sys.argv[5])

def clusters(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    n = int(data[:end].decode().split('element vertex ')[1].split()[0])
    body = data[end:]
    assert len(body) == 16 * n, (path, len(body), n)
    return set(body[15::16])

names = sorted(os.listdir(out))
# One cloud per frame of the senders that ran throughout: no instant twice, none lost.
assert len(names) == frames + 10, 'the receiver wrote %d clouds, not %d' % (len(names), frames + 10)
every = set(range(12))
state = 'before'  # before the kill, without the cluster, back
without = back = 0
first_back = None
for name in names:
    got = clusters(os.path.join(out, name))
    if not got:
        continue  # an empty-studio frame
    if state == 'before' and got == every - {victim}:
        state = 'without'
    if state == 'without':
        if got == every:
            state = 'back'
            first_back = name
        else:
            assert got == every - {victim}, (name, sorted(got))
            without += 1
    if state == 'back' and got == every:
        back += 1
assert without > 0, 'no cloud without cluster %d after its sender was killed' % victim
assert first_back, 'cluster %d never came back after its sender was started again' % victim
written_ns = os.stat(os.path.join(out, first_back)).st_mtime_ns
print('ok: %d clouds; %d without cluster %d after its sender was killed, %d with all 12 again '
      'after it was started again' % (len(names), without, victim, back))
print('taken back: the first cloud with cluster %d again was written %.0f ms after its sender '
      'was started again, %.0f ms after it connected' %
      (victim, (written_ns - restart_ns) / 1e6, (written_ns - connected_ns) / 1e6))
PY
