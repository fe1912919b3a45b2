#!/bin/sh
# Distributed capture on 127.0.0.1 over SRT, encrypted with a passphrase file: the fusion
# receiver and 12 cluster senders as separate processes (pipelines/fusion-receiver.sh and
# pipelines/cluster-sender.sh with --passphrase-file, ground-truth depth). Checks:
# - a passphrase file others can read is refused, by the receiver and by a sender, with an error
#   naming the file, and nothing runs;
# - a sender with a wrong passphrase (cluster 7's frames sent to cluster 3's port before cluster
#   3's sender starts) is refused: it fails saying so, the receiver warns naming the cause, and
#   nothing of it is fused (cluster 3's clouds are cluster 3's own);
# - clouds with all 12 clusters before the kill below equal, byte for byte, those of the same
#   fusion in one process (as tests/pipelines/distributed.sh checks over TCP);
# - sender 5, killed (SIGKILL) once the receiver has written 30 clouds, is taken back when it is
#   started again (45 frames): clouds without cluster 5, then with all 12 again; every frame of
#   the others is fused once;
# - the passphrase is on no command line and in no log (the receiver runs with srtobject's debug
#   log at DEBUG, which would print it).
#
# Usage: tests/pipelines/srt_link.sh SOURCE_ROOT [FRAMES]
#   FRAMES  performer frames of the 11 senders that are not killed (default 150)
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
root=$1
frames=${2:-150}
victim=5
base=$((20000 + ($$ % 600) * 20))  # 12 UDP ports of this run, 20 apart per run
out=$(mktemp -d)
groups=
. "$root/tests/pipelines/cluster_rig.sh"

fail() { echo "FAIL: $*"; exit 1; }
(umask 077; head -c 30 /dev/urandom | base64 >"$out/link.pass")
(umask 077; head -c 30 /dev/urandom | base64 >"$out/wrong.pass")
cp "$out/link.pass" "$out/open.pass"
chmod 644 "$out/open.pass"

# A file others can read: refused at the start, naming the file. refused NAME COMMAND...
refused() {
  name=$1
  shift
  status=0
  timeout 60 "$@" >"$out/open-$name.log" 2>&1 || status=$?
  [ "$status" -ne 0 ] && [ "$status" -ne 124 ] || fail "the $name ran with an open passphrase file ($status)"
  grep -q "$out/open.pass: the passphrase file is open to others" "$out/open-$name.log" ||
    { cat "$out/open-$name.log"; fail "the $name's error does not name the open file"; }
}
refused receiver "$root/pipelines/fusion-receiver.sh" --clusters 1 --base-port "$base" \
  --out "$out/refused" --passphrase-file "$out/open.pass"
refused sender "$root/pipelines/cluster-sender.sh" 0 --truth --frames 1 --base-port "$base" \
  --passphrase-file "$out/open.pass"
echo "ok: a passphrase file others can read is refused by both ends, naming it"

# The reference: the same 12 sources and fusion in one process.
fuse_reference

# The receiver over SRT, with srtobject's debug log on (it would print the passphrase).
link="--passphrase-file $out/link.pass"
export GST_DEBUG=srtobject:6,ticlusterlinksrc:4
start_receiver
unset GST_DEBUG

# A sender with the wrong passphrase, cluster 7's frames to cluster 3's port: refused.
status=0
timeout 60 "$root/pipelines/cluster-sender.sh" 7 --truth --frames 20 --base-port $((base - 4)) \
  --passphrase-file "$out/wrong.pass" >"$out/wrong-sender.log" 2>&1 || status=$?
[ "$status" -ne 0 ] && [ "$status" -ne 124 ] ||
  { cat "$out/wrong-sender.log"; fail "the sender with a wrong passphrase did not fail ($status)"; }
grep -q "Incorrect passphrase" "$out/wrong-sender.log" ||
  { cat "$out/wrong-sender.log"; fail "the sender with a wrong passphrase does not say why it failed"; }
i=0
until grep -q "could not connect: the SRT handshake failed, most likely because its passphrase" "$out/receiver.log"; do
  i=$((i + 1))
  [ "$i" -lt 100 ] || { cat "$out/receiver.log"; fail "the receiver does not report the refused sender"; }
  sleep 0.1
done
echo "ok: a sender with a wrong passphrase fails ('Incorrect passphrase'), and the receiver warns"

start_senders "$victim"
first=$endless
# The passphrase on no command line, while all run.
if grep -l -a -F -f "$out/link.pass" /proc/[0-9]*/cmdline 2>/dev/null; then
  fail "the passphrase is on a command line"
fi

wait_clouds 30
kill -9 "-$first"
# SRT notices the silent sender after its peer idle timeout (5 s); its stream then ends and the
# receiver listens again (its log at INFO says when).
i=0
until grep -q "ticlusterlinksrc$victim.*listening again for the next sender" "$out/receiver.log"; do
  i=$((i + 1))
  # (The killed sender may have been up to SRT's buffers ahead, which a loaded machine fuses first.)
  [ "$i" -lt 1800 ] || { cat "$out/receiver.log"; fail "the receiver does not listen for cluster $victim again"; }
  sleep 0.1
done
# shellcheck disable=SC2086
setsid "$root/pipelines/cluster-sender.sh" "$victim" --truth --frames 45 --empty-frames 0 \
  --base-port "$base" $link >"$out/sender-$victim-again.log" 2>&1 &
groups="$groups $!"

i=0
while kill -0 "$receiver" 2>/dev/null; do
  i=$((i + 1))
  [ "$i" -lt 1800 ] || { cat "$out/receiver.log"; fail "the receiver did not end: fusion stalled"; }
  sleep 0.1
done
wait "$receiver" || { cat "$out/receiver.log"; fail "the receiver failed"; }
tail -n 1 "$out/receiver.log"
for f in "$out"/*.log; do
  if grep -q -a -F -f "$out/link.pass" "$f"; then fail "the passphrase is in $(basename "$f")"; fi
done
grep -q "srtobject" "$out/receiver.log" || fail "no srtobject log: the passphrase check saw nothing"

python3 - "$out" "$frames" "$victim" <<'PY'
import os, sys
out, frames, victim = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])

def clusters(path):
    data = open(path, 'rb').read()
    end = data.index(b'end_header\n') + len(b'end_header\n')
    n = int(data[:end].decode().split('element vertex ')[1].split()[0])
    body = data[end:]
    assert len(body) == 16 * n, (path, len(body), n)
    return set(body[15::16]), data

names = sorted(os.listdir(os.path.join(out, 'dist')))
print('clusters per cloud:', ' '.join(str(len(clusters(os.path.join(out, 'dist', n))[0]))
                                      for n in names))
# The restarted sender, late on a loaded machine, may go on alone after the 11 others ended: its
# last frames are then clouds of its cluster only, after the run's frames + 10.
tail = 0
while tail < len(names) and clusters(os.path.join(out, 'dist', names[-1 - tail]))[0] == {victim}:
    tail += 1
assert len(names) - tail == frames + 10, 'the receiver wrote %d clouds (%d of cluster %d alone at the end), not %d' % (
    len(names), tail, victim, frames + 10)
names = names[:len(names) - tail]
every = set(range(12))
state = 'before'
same = without = back = 0
for name in names:
    got, data = clusters(os.path.join(out, 'dist', name))
    if not got:
        continue  # an empty-studio frame
    if state == 'before':
        if got == every:
            ref = open(os.path.join(out, 'ref', name), 'rb').read()
            assert data == ref, name + ' differs from the one-process fusion'
            same += 1
            continue
        state = 'without'
    if state == 'without':
        if got == every:
            state = 'back'
        else:
            assert got == every - {victim}, (name, sorted(got))
            without += 1
    if state == 'back':
        # All 12 until the restarted sender's 45 frames end, then the 11 others.
        assert got in (every, every - {victim}), (name, sorted(got))
        back += got == every
assert same > 0, 'no cloud with all 12 clusters before the kill'
assert without > 0, 'no cloud without cluster %d after its sender was killed' % victim
assert back > 0, 'cluster %d never came back after its sender was started again' % victim
print('ok: %d clouds over SRT; %d with all 12 clusters identical to one-process fusion, %d '
      'without cluster %d after its sender was killed, %d with all 12 again after it was started '
      'again' % (len(names), same, without, victim, back))
PY
