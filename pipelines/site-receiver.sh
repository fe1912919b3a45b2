#!/bin/sh
# Site B: receives site A's skeleton-coded performer over RTP with RTCP (rtpbin, AVPF profile,
# picture loss indication on), decodes it and shows it in a window. A lost packet makes the
# depayloader ask for a key frame, which rtpbin sends to the sender as an RTCP PLI.
#
# Usage: pipelines/site-receiver.sh [SENDER] [PORT]
#   SENDER  the sending site, for the RTCP reports (default 127.0.0.1)
#   PORT    RTP on local PORT, RTCP on PORT+1; RTCP to SENDER:PORT+5 (default 5000)
# Environment: TI_SINK, what shows the decoded clouds (default: tirender ! videoconvert !
# autovideosink); TI_LOSS, a fraction of RTP packets to drop on purpose (default 0), to see the
# recovery; TI_RECORD, a file to record the session's coded frames to (pipelines/replay-session.sh
# plays it back). GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
set -eu
sender=${1:-127.0.0.1}
port=${2:-5000}
sink=${TI_SINK:-tirender show-skeleton=true ! videoconvert ! autovideosink}
# The socket buffer must hold a key frame's burst (about 150 packets) while the receiver is busy:
# 4 MiB. Linux caps it at net.core.rmem_max; udpsrc warns when it gets less (raise the limit with
# sysctl then).
caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-TI-SKEL,payload=96,rtcp-fb-nack-pli=(boolean)true"
record=""
if [ -n "${TI_RECORD:-}" ]; then
  record="tee name=rec ! queue ! gdppay ! filesink location=$TI_RECORD rec. ! queue !"
fi
# shellcheck disable=SC2086 # the sink and the recording are meant to split into words
exec gst-launch-1.0 rtpbin name=rb rtp-profile=avpf latency=200 \
  udpsrc port="$port" caps="$caps" buffer-size=4194304 ! identity drop-probability="${TI_LOSS:-0}" ! rb.recv_rtp_sink_0 \
  udpsrc port=$((port + 1)) ! rb.recv_rtcp_sink_0 \
  rb.send_rtcp_src_0 ! udpsink host="$sender" port=$((port + 5)) sync=false async=false \
  rb. ! rtptiskeldepay ! $record tiskeldec post-messages=true ! $sink
