#!/bin/sh
# One cluster computer of the distributed capture: the synthetic studio's cluster CLUSTER ->
# titrinocular (depth and registered colour) -> tirgbdenc (lossless RLE + zlib) ->
# ticlusterlinksink (gdppay, then TCP, or SRT with --passphrase-file) to the fusion receiver
# (pipelines/fusion-receiver.sh), which listens on BASE_PORT + CLUSTER.
#
# Usage: pipelines/cluster-sender.sh CLUSTER [options]
#   --host H        the receiver (default 127.0.0.1)
#   --base-port P   the receiver's first port (default 5100); this cluster sends to P + CLUSTER
#   --frames N      performer frames (default 150, 10 s at 15 frames/s); before them come 10
#                   frames of the empty studio, from which titrinocular learns the background
#   --empty-frames E  frames of the empty studio before the performer (default 10); with
#                   --truth, 0 makes a restarted sender's first frames count at once
#   --truth         send the studio's ground-truth depth instead of titrinocular's
#   --live          a live source, as cameras are: frames stamped with their capture time in
#                   this pipeline (the receiver can only fuse live senders whose pipelines share
#                   a clock and base time: docs/fusion.md). Default: frame n stamped n / 15 s,
#                   the same in every sender, paced to 15 frames/s by the sink
#   --rig FILE      the studio's rig (calibration): read from FILE when it exists, else
#                   written to it (no spaces in the path)
#   --passphrase-file FILE  send over SRT (UDP) encrypted with the passphrase in FILE, for a link
#                   that leaves the capture room; the receiver needs the same file. Make it with
#                   (umask 077; head -c 30 /dev/urandom | base64 > link.pass); it must be
#                   readable by its owner only (no spaces in the path). Default: plain TCP
# GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
#
# Why GDP over TCP: the link must be lossless (a zlib frame cannot be decoded in part) and must
# keep each frame's timestamp, by which the receiver fuses the frames of one instant; gdppay
# carries caps (with the calibration), timestamps and events. docs/fusion.md has the details.
set -eu
usage() { sed -n '7,25p' "$0" >&2; exit 2; }
[ $# -ge 1 ] || usage
cluster=$1
shift
host=127.0.0.1
base=5100
frames=150
empty=10
truth=false
live=false
rig=
link=
while [ $# -gt 0 ]; do
  case $1 in
    --host) host=$2; shift 2 ;;
    --base-port) base=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --empty-frames) empty=$2; shift 2 ;;
    --truth) truth=true; shift ;;
    --live) live=true; shift ;;
    --rig) case $2 in *' '*) echo "cluster-sender: no spaces in the rig path, please" >&2; exit 2 ;; esac
           rig="rig=$2"; shift 2 ;;
    --passphrase-file) case $2 in *' '*|'') echo "cluster-sender: no spaces in the passphrase file's path, please" >&2; exit 2 ;; esac
           link="transport=srt passphrase-file=$2"; shift 2 ;;
    *) usage ;;
  esac
done
case $cluster in ''|*[!0-9]*) echo "cluster-sender: CLUSTER must be a number, not '$cluster'" >&2; exit 2 ;; esac
case $empty in ''|*[!0-9]*) echo "cluster-sender: --empty-frames must be a number, not '$empty'" >&2; exit 2 ;; esac
cluster=$(echo "$cluster" | sed 's/^0*\([0-9]\)/\1/')  # 08 is 8, not an octal error
port=$((base + cluster))
src="tistudiosrc cluster=$cluster empty-frames=$empty num-buffers=$((frames + empty)) is-live=$live $rig"
if [ "$truth" = true ]; then
  depth="$src output=rgbd"
else
  depth="$src ! titrinocular learn-frames=$empty"
fi
# shellcheck disable=SC2086  # $depth and $link are lists of words
exec gst-launch-1.0 -q $depth ! tirgbdenc ! ticlusterlinksink host="$host" port="$port" $link
