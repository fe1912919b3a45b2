#!/bin/sh
# The local loop: both sites in one gst-launch-1.0 pipeline on this machine, over UDP on
# 127.0.0.1 with RTCP, to see the whole path at once. Site A's half is site-sender.sh's (the
# studio performer's true depth from 12 clusters, fused, tracked, coded, RTP with retransmission);
# site B's half is site-receiver.sh's (rtptiskelguard, rtpsession, rtprtxreceive, jitter buffer,
# depayloader, a bounded queue, decoder) and shows the decoded performer in a window. The
# receiving half never sees the end of the stream (RTP has none): stop it with Ctrl-C.
#
# Usage: pipelines/local-loop.sh [FRAMES] [PORT]
#   FRAMES  frames of the performance to send, at 15 frames/s (default 150: ten seconds)
#   PORT    RTP on PORT, RTCP on PORT+1, RTCP back to the sending half on PORT+5 (default 5100)
# Environment: TI_SINK, what shows the decoded clouds (default: tirender show-skeleton=true !
# videoconvert ! autovideosink); TI_LOSS, a fraction of RTP packets to drop on purpose;
# TI_LATENCY, the jitter buffer's latency in ms (default 150). GST_PLUGIN_PATH must point at the
# plugin (e.g. build/plugins).
set -eu
frames=${1:-150}
port=${2:-5100}
sink=${TI_SINK:-tirender show-skeleton=true ! videoconvert ! autovideosink}
caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-TI-SKEL,payload=96,rtcp-fb-nack-pli=(boolean)true"
sources=""
i=0
while [ $i -lt 12 ]; do
  sources="$sources tistudiosrc cluster=$i output=rgbd num-buffers=$frames is-live=true ! queue ! f.sink_$i"
  i=$((i + 1))
done
# The sinks do not wait for a first buffer (async=false): the receiving half's first buffer comes
# only after the sending half's sinks have played theirs.
# shellcheck disable=SC2086 # the sources and the sink are meant to split into words
exec gst-launch-1.0 rtpbin name=rb rtp-profile=avpf \
  tifuse name=f ! tiskeltrack ! tiskelenc ! rtptiskelpay ! \
  rtprtxsend max-size-packets=1000 max-size-time=2000 payload-type-map=application/x-rtp-pt-map,96=\(uint\)97 ! \
  rb.send_rtp_sink_0 \
  rb.send_rtp_src_0 ! udpsink host=127.0.0.1 port="$port" sync=false async=false \
  rb.send_rtcp_src_0 ! udpsink host=127.0.0.1 port=$((port + 1)) sync=false async=false \
  udpsrc port=$((port + 5)) ! rb.recv_rtcp_sink_0 \
  rtpsession name=s rtp-profile=avpf rtcp-fraction=64000 \
  udpsrc port="$port" caps="$caps" buffer-size=4194304 ! identity drop-probability="${TI_LOSS:-0}" ! \
  rtptiskelguard rtx-payload-type=97 ! s.recv_rtp_sink \
  s.recv_rtp_src ! rtprtxreceive payload-type-map=application/x-rtp-pt-map,96=\(uint\)97 ! \
  rtpjitterbuffer latency="${TI_LATENCY:-150}" do-retransmission=true rtx-next-seqnum=false ! \
  rtptiskeldepay ! queue leaky=downstream max-size-buffers=30 max-size-bytes=4194304 max-size-time=0 ! \
  tiskeldec max-errors=-1 post-messages=true ! $sink \
  udpsrc port=$((port + 1)) ! rtptiskelrtcpguard ! s.recv_rtcp_sink \
  s.send_rtcp_src ! udpsink host=127.0.0.1 port=$((port + 5)) sync=false async=false \
  $sources
