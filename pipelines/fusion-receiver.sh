#!/bin/sh
# The fusion machine of the distributed capture: listens for CLUSTERS cluster senders
# (pipelines/cluster-sender.sh) on TCP ports BASE_PORT .. BASE_PORT + CLUSTERS - 1 (UDP ports for
# SRT with --passphrase-file), decodes their
# RLE + zlib depth and colour (tirgbddec), fuses them into one point cloud per frame (tifuse) and
# writes the clouds as PLY files, then prints what it wrote.
#
# Usage: pipelines/fusion-receiver.sh [options] [-- TIFUSE_PROPERTIES...]
#   --clusters N    how many senders (default 12)
#   --host H        the address to listen on (default 127.0.0.1)
#   --base-port P   the first port (default 5100); the sender of cluster C connects to P + C
#   --out DIR       where the clouds go, as cloud-00000.ply, ... (default fusion-out); clouds
#                   of an earlier run there are removed first
#   --passphrase-file FILE  receive over SRT (UDP) encrypted with the passphrase in FILE, the
#                   senders' file (readable by its owner only; no spaces in the path); a sender
#                   with another passphrase is refused with a warning. Default: plain TCP
# e.g. pipelines/fusion-receiver.sh --out clouds -- voxel-size=0.006 outlier-removal=true
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
#
# The receiver fuses frames by their timestamps, which the senders' frames keep over the link;
# a sender that dies closes its connection, which ends its input, and fusion goes on without it.
# It ends when every sender has ended. It waits for every connected sender (it is not live): a
# sender that hangs without closing its connection holds fusion up until it goes.
set -eu
usage() { sed -n '8,19p' "$0" >&2; exit 2; }
clusters=12
host=127.0.0.1
base=5100
out=fusion-out
link=
while [ $# -gt 0 ]; do
  case $1 in
    --clusters) clusters=$2; shift 2 ;;
    --host) host=$2; shift 2 ;;
    --base-port) base=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --passphrase-file) case $2 in *' '*|'') echo "fusion-receiver: no spaces in the passphrase file's path, please" >&2; exit 2 ;; esac
           link="transport=srt passphrase-file=$2"; shift 2 ;;
    --) shift; break ;;
    *) usage ;;
  esac
done
case $clusters in ''|*[!0-9]*) usage ;; esac
[ "$clusters" -ge 1 ] || usage
mkdir -p "$out"
rm -f "$out"/cloud-*.ply
inputs=
i=0
while [ "$i" -lt "$clusters" ]; do
  inputs="$inputs ticlusterlinksrc host=$host port=$((base + i)) $link ! tirgbddec ! queue max-size-buffers=4 ! f.sink_$i"
  i=$((i + 1))
done
# gst-launch-1.0 -q does not print warnings: over SRT, the link's (a sender refused for its
# passphrase) go to the log (the user's GST_DEBUG, given after, wins).
[ -z "$link" ] || export GST_DEBUG="ticlusterlinksrc:2,ticlusterlink:2${GST_DEBUG:+,$GST_DEBUG}"
start=$(date +%s)
# gst-launch-1.0 runs as a child, so that the summary can follow: pass signals on to it.
# shellcheck disable=SC2086  # $inputs and "$@" are lists of words
gst-launch-1.0 -q tifuse name=f "$@" ! tiplyenc ! multifilesink location="$out/cloud-%05d.ply" \
  $inputs &
child=$!
trap 'kill -TERM "$child" 2>/dev/null' TERM
trap 'kill -INT "$child" 2>/dev/null' INT
trap 'kill -HUP "$child" 2>/dev/null' HUP
status=0
wait "$child" || status=$?
# A signal interrupts the first wait; wait again for the child to finish.
while kill -0 "$child" 2>/dev/null; do wait "$child" || status=$?; done
[ "$status" -eq 0 ] || { echo "fusion-receiver: gst-launch-1.0 failed ($status)" >&2; exit "$status"; }
end=$(date +%s)
# Summary: clouds written and their size (the PLY headers say how many points).
n=0
points=0
for f in "$out"/cloud-*.ply; do
  [ -e "$f" ] || continue
  v=$(head -c 400 "$f" | sed -n 's/^element vertex \([0-9]*\).*/\1/p' | head -n 1)
  n=$((n + 1))
  points=$((points + ${v:-0}))
done
if [ "$n" -gt 0 ]; then
  echo "fusion-receiver: $n clouds from $clusters clusters in $out, $((points / n)) points per" \
    "cloud on average, $((end - start)) s"
else
  echo "fusion-receiver: no clouds written to $out" >&2
  exit 1
fi
