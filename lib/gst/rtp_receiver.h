// The receiving end of a site's RTP stream (docs/rtp-payload.md) as one bin: rtpbin with the
// AVPF profile and picture loss indication, RFC 4588 retransmission (rtprtxreceive as rtpbin's
// auxiliary receiver, the jitter buffer asking for lost packets), RTCP back to the sender. Its
// "src" pad gives the stream's RTP packets in order, for rtptiskeldepay.
//
// rtpbin asks for its auxiliary receiver when a receiving pad is requested, so it cannot be set
// up from a gst-launch description; pipelines/site-receiver.sh spells the same elements out.
//
// Thread-safety: make_rtp_receiver() may be called from any thread; the bin is a GstElement.
#pragma once

#include <gst/gst.h>

#include <string>

namespace ti::gst {

struct RtpReceiverSettings {
  int port = 5000;                   // RTP on port, RTCP on port + 1
  std::string sender = "127.0.0.1";  // RTCP reports go to sender:port + 5
  int latency_ms = 150;              // the jitter buffer's; must hold a retransmission's round trip
  bool retransmission = true;
  double drop_probability = 0;  // of RTP packets dropped on purpose before rtpbin (tests, demos)
};

// A new floating bin; nullptr with `error` set when an element is missing or will not link.
GstElement* make_rtp_receiver(const RtpReceiverSettings& settings, std::string& error);

}  // namespace ti::gst
