#!/bin/sh
# Site A: the studio performer captured (12 clusters' true depth), fused, tracked, coded by the
# skeleton codec and sent over RTP with RTCP (rtpbin, AVPF profile), so that the receiver's
# picture loss indications reach the encoder as key frame requests. rtprtxsend keeps the last
# two seconds of packets and sends again, at once, those the receiver reports lost (RTCP NACK;
# RFC 4588 retransmission, payload type 97, its own SSRC).
#
# Usage: pipelines/site-sender.sh [HOST] [PORT] [FRAMES]
#   HOST    the receiving site (default 127.0.0.1)
#   PORT    RTP to HOST:PORT, RTCP to HOST:PORT+1; RTCP from the receiver on local PORT+5
#           (default 5000)
#   FRAMES  frames of the performance to send, at 15 frames/s (default 150: ten seconds)
# It ends by itself once its last frame is out, with or without a receiver listening. rtpbin's
# session ends its RTCP output (and the pipeline waits for that end) only if its RTP input already
# shows the end of the stream when it sends its BYE; but it sends the BYE the moment the end
# arrives, often before the input shows it, and never again. So the coded stream also goes to the
# session's receiving side with every packet dropped (identity): the end arriving there always
# ends the RTCP output, a moment after the BYE.
# Environment: TI_KEY_INTERVAL (tiskelenc's key-frame-interval, default 150), TI_LEVEL (its
# residual-level, default 25), TI_RTX=0 to send nothing again, TI_RECORD a file to record the
# coded frames sent to (gdppay, as site-receiver.sh records what it receives). GST_PLUGIN_PATH must point at the
# plugin (e.g. build/plugins).
# The link is SRTP and SRTCP with the key in TI_KEY_FILE (the receiver's file); without it the
# script refuses to start unless TI_INSECURE=1 (pipelines/site-key.sh, docs/security.md):
#   TI_KEY_FILE=site.key pipelines/site-sender.sh 127.0.0.1 5000
set -eu
. "$(dirname "$0")/site-key.sh"
site_link site-sender
host=${1:-127.0.0.1}
port=${2:-5000}
frames=${3:-150}
sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=$frames is-live=true ! queue ! f.sink_$i"
  i=$((i + 1))
done
rtx="rtprtxsend max-size-packets=1000 max-size-time=2000 payload-type-map=application/x-rtp-pt-map,96=(uint)97 !"
[ "${TI_RTX:-1}" = 0 ] && rtx=""
record=""
if [ -n "${TI_RECORD:-}" ]; then
  record="tee name=rec ! queue ! gdppay ! filesink location=$TI_RECORD rec. ! queue !"
fi
# shellcheck disable=SC2086 # the source list is meant to split into words
exec gst-launch-1.0 -e rtpbin name=rb rtp-profile=avpf \
  tifuse name=f ! tiskeltrack ! \
  tiskelenc key-frame-interval="${TI_KEY_INTERVAL:-150}" residual-level="${TI_LEVEL:-25}" ! \
  $record rtptiskelpay ! tee name=coded ! $rtx rb.send_rtp_sink_0 \
  coded. ! identity drop-probability=1 ! rb.recv_rtp_sink_0 \
  rb.send_rtp_src_0 ! $protect_rtp udpsink host="$host" port="$port" \
  rb.send_rtcp_src_0 ! $protect_rtcp udpsink host="$host" port=$((port + 1)) sync=false async=false \
  udpsrc port=$((port + 5)) caps=$rtcp_type ! $unprotect_rtcp rb.recv_rtcp_sink_0 $sources
