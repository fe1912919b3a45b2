#!/bin/sh
# Site B: receives site A's skeleton-coded performer over RTP with RTCP (AVPF profile, picture
# loss indication on), decodes it and shows it in a window. The jitter buffer asks for a lost
# packet again (RTCP NACK), rtprtxreceive turns the retransmission (RFC 4588, payload type 97)
# back into the packet; a packet still missing when the jitter buffer must go on makes the
# depayloader ask for a key frame, which goes to the sender as an RTCP PLI.
#
# These are the elements rtpbin would hold (rtpsession, rtpjitterbuffer), spelled out so that
# rtprtxreceive can sit between the session and the jitter buffer, and rtptiskelguard before the
# session (rtpbin would also add an rtpssrcdemux, whose new pad for a restarted sender nothing in
# a gst-launch line links).
# The session may spend up to 64 kB/s on RTCP (rtcp-fraction), so that it sends each request
# for a lost packet at once instead of with its next report, 0.7 s later by default. With TI_RTX=0
# there is no retransmission.
#
# Usage: pipelines/site-receiver.sh [SENDER] [PORT]
#   SENDER  the sending site, for the RTCP reports (default 127.0.0.1)
#   PORT    RTP on local PORT, RTCP on PORT+1; RTCP to SENDER:PORT+5 (default 5000)
# Environment: TI_SINK, what shows the decoded clouds (default: tirender ! videoconvert !
# autovideosink); TI_LOSS, a fraction of RTP packets to drop on purpose (default 0), to see the
# recovery; TI_RECORD, a file to record the session's coded frames to (pipelines/replay-session.sh
# plays it back); TI_LATENCY, the jitter buffer's latency in ms (default 200); TI_RTX=0, no
# retransmission. GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
# The link is SRTP and SRTCP with the key in TI_KEY_FILE (the sender's file); without it the
# script refuses to start unless TI_INSECURE=1 (pipelines/site-key.sh, docs/security.md).
# tisrtpdec comes right after each udpsrc: a packet that does not authenticate (no key, a wrong
# key, altered) or a replay is dropped and counted there, with a warning a second at most.
#   TI_KEY_FILE=site.key pipelines/site-receiver.sh 127.0.0.1 5000
set -eu
. "$(dirname "$0")/site-key.sh"
site_link site-receiver
sender=${1:-127.0.0.1}
port=${2:-5000}
sink=${TI_SINK:-tirender show-skeleton=true ! videoconvert ! autovideosink}
# The socket buffer must hold a key frame's burst (about 150 packets) while the receiver is busy:
# 4 MiB. Linux caps it at net.core.rmem_max; udpsrc warns when it gets less (raise the limit with
# sysctl then).
caps="$rtp_type,media=application,clock-rate=90000,encoding-name=X-TI-SKEL,payload=96,rtcp-fb-nack-pli=(boolean)true"
record=""
if [ -n "${TI_RECORD:-}" ]; then
  record="tee name=rec ! queue ! gdppay ! filesink location=$TI_RECORD rec. ! queue !"
fi
latency=${TI_LATENCY:-200}
# Blocks of 256 kB and more (clouds, key frames) straight from the system and back to it when
# freed: glibc otherwise raises this threshold as such blocks are freed, and a long run's heaps
# fragment (as ti-demo sets it with mallopt).
export MALLOC_MMAP_THRESHOLD_="${MALLOC_MMAP_THRESHOLD_:-262144}"
# rtptiskelguard lets in only well-formed X-TI-SKEL packets of one sender at a time, before the
# session keeps any state about them (docs/reliability.md): stray or hostile packets open no
# source, and a sender restarted (a new SSRC) is taken once the old one has been silent for half
# a second. There is no rtpssrcdemux: one sender's packets reach one jitter buffer, and the
# depayloader names the SSRC in its key frame requests. rtptiskelrtcpguard does the same for the
# RTCP port: reports of a bounded set of SSRCs.
guard="rtptiskelguard rtx-payload-type=97"
rtx="rtprtxreceive payload-type-map=application/x-rtp-pt-map,96=\(uint\)97 !"
retransmission=true
if [ "${TI_RTX:-1}" = 0 ]; then
  guard="rtptiskelguard"
  rtx=""
  retransmission=false
fi
input="udpsrc port=$port caps=$caps buffer-size=4194304 ! identity drop-probability=${TI_LOSS:-0} ! $unprotect_rtp $guard"
# A network receiver never gives up on corrupt frames (max-errors=-1): anyone can send them. The
# frames wait for the decoder in a bounded queue that drops the oldest when full: a sender (or a
# hostile one) faster than the decoder costs frames, never memory.
output="rtptiskeldepay ! $record queue leaky=downstream max-size-buffers=30 max-size-bytes=4194304 max-size-time=0 ! tiskeldec max-errors=-1 post-messages=true ! $sink"
rtcp_back="$protect_rtcp udpsink host=$sender port=$((port + 5)) sync=false async=false"
# shellcheck disable=SC2086 # the pipeline pieces are meant to split into words
exec gst-launch-1.0 rtpsession name=s rtp-profile=avpf rtcp-fraction=64000 \
  $input ! s.recv_rtp_sink \
  s.recv_rtp_src ! $rtx \
  rtpjitterbuffer latency="$latency" do-retransmission=$retransmission rtx-next-seqnum=false ! \
  $output \
  udpsrc port=$((port + 1)) caps=$rtcp_type ! $unprotect_rtcp rtptiskelrtcpguard ! s.recv_rtcp_sink \
  s.send_rtcp_src ! $rtcp_back
