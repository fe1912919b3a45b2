#!/bin/sh
# Distributed capture on 127.0.0.1: the fusion receiver and 12 cluster senders as separate
# processes (pipelines/fusion-receiver.sh, pipelines/cluster-sender.sh, ground-truth depth),
# one sender killed mid-stream. Checks:
# - the receiver ends by itself and writes one cloud per frame;
# - clouds with all 12 clusters equal, byte for byte, those of the same fusion in one process;
# - after the kill, clouds come from the 11 others only (fusion did not stall).
set -eu
root=$1
frames=${2:-100}
killed=5
base=$((20000 + ($$ % 600) * 20))  # 12 TCP ports of this run: below the ephemeral range, 20 apart per run
out=$(mktemp -d)
groups=
. "$root/tests/pipelines/cluster_rig.sh"

# The reference: the same 12 sources and fusion in one process.
fuse_reference

# The receiver, then the senders once it listens on every port; sender $killed endless: it dies
# mid-stream.
start_receiver
start_senders "$killed"
victim=$endless

# Kill the victim mid-stream: once the receiver has fused its first performer frame, so that it
# has sent at least that much. It cannot be far ahead of the receiver: its sink paces it to the
# frames' timestamps (15 frames/s) and the receiver's queues are short, so what it has sent by
# then (the receiver's progress plus what the socket buffers hold) is well short of all frames.
i=0
while [ "$(ls "$out/dist" 2>/dev/null | wc -l)" -lt 11 ]; do
  i=$((i + 1))
  [ "$i" -lt 1200 ] || { echo "the receiver writes no clouds"; cat "$out/receiver.log"; exit 1; }
  sleep 0.1
done
kill -9 "$victim"
# The receiver must end by itself (every sender ended or died).
i=0
while kill -0 "$receiver" 2>/dev/null; do
  i=$((i + 1))
  [ "$i" -lt 1200 ] || { echo "the receiver did not end: fusion stalled"; cat "$out/receiver.log"; exit 1; }
  sleep 0.1
done
wait "$receiver" || { echo "the receiver failed"; cat "$out/receiver.log"; exit 1; }
cat "$out/receiver.log"

python3 - "$out" "$frames" "$killed" <<'PY'
import os, sys
out, frames, killed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])

def clusters(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    header = data[:end].decode()
    n = int(header.split('element vertex ')[1].split()[0])
    assert 'property uchar cluster' in header, path
    body = data[end:]
    assert len(body) == 16 * n, (path, len(body), n)
    return set(body[15::16]), data

total = frames + 10
dist = sorted(os.listdir(os.path.join(out, 'dist')))
ref = sorted(os.listdir(os.path.join(out, 'ref')))
assert len(ref) == total, ('reference', len(ref))
assert len(dist) == total, 'the receiver wrote %d clouds, not %d' % (len(dist), total)
full = without = 0
for name in dist:
    got, data = clusters(os.path.join(out, 'dist', name))
    want, ref_data = clusters(os.path.join(out, 'ref', name))
    if not want:
        continue  # an empty-studio frame
    if got == want:
        assert data == ref_data, name + ' differs from the one-process fusion'
        full += 1
    else:
        assert got == want - {killed}, (name, sorted(got))
        without += 1
assert full >= 1 and without > 0, (full, without)
# Once gone, the killed cluster does not come back.
seen_gap = False
for name in dist:
    got, _ = clusters(os.path.join(out, 'dist', name))
    if got and killed not in got:
        seen_gap = True
    assert not (seen_gap and killed in got), name
print('ok: %d clouds; %d with all 12 clusters, identical to one-process fusion; %d after the '
      'kill without cluster %d' % (len(dist), full, without, killed))
PY
