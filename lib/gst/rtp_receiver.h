// The receiving end of a site's RTP stream (docs/rtp-payload.md) as one bin: rtptiskelguard (one
// well-formed sender at a time; docs/reliability.md) and rtptiskelrtcpguard (reports of a bounded
// set of SSRCs), rtpsession with the AVPF profile and
// picture loss indication, RFC 4588 retransmission (rtprtxreceive, the jitter buffer asking for
// lost packets), RTCP back to the sender. Its "src" pad gives the stream's RTP packets in order,
// for rtptiskeldepay, which names the sender's SSRC in its key frame requests.
//
// The same elements as pipelines/site-receiver.sh. There is no rtpssrcdemux (as rtpbin would
// have): the guard passes one sender at a time, and a sender restarted with a new SSRC reaches the
// same jitter buffer and depayloader instead of a new pad that nothing links.
//
// Thread-safety: the functions may be called from any thread; the bin is a GstElement.
#pragma once

#include <gst/gst.h>

#include <string>

#include "gst/srtp_link.h"

namespace ti::gst {

struct RtpReceiverSettings {
  int port = 5000;                   // RTP on port, RTCP on port + 1
  std::string sender = "127.0.0.1";  // RTCP reports go to sender:port + 5
  int latency_ms = 150;              // the jitter buffer's; must hold a retransmission's round trip
  bool retransmission = true;
  double drop_probability = 0;  // of RTP packets dropped on purpose before the guard (tests, demos)
  // SRTP and SRTCP (tisrtpdec after both udpsrcs, named "srtp" and "srtcp"; tisrtpenc, named
  // "srtcp-out", before the RTCP back), or the clear when link.key_file is empty.
  SrtpLink link;
};

// The receiver as a gst-launch description that ends with the jitter buffer, whose src is its one
// unlinked pad: append " ! rtptiskeldepay ! ..." to go on. Throws core::Error as
// srtp_protect_step.
std::string rtp_receiver_description(const RtpReceiverSettings& settings);

// A new floating bin; nullptr with `error` set when an element is missing or will not link, or
// the key file path cannot be used.
GstElement* make_rtp_receiver(const RtpReceiverSettings& settings, std::string& error);

}  // namespace ti::gst
