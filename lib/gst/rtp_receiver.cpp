#include "rtp_receiver.h"

#include <sstream>

#include "core/error.h"

namespace ti::gst {

std::string rtp_receiver_description(const RtpReceiverSettings& s) {
  std::ostringstream d;
  // The session may spend up to 64 kB/s on RTCP (a few kbit/s in practice), so that it sends a
  // request for a lost packet (RTCP NACK) at once instead of with its next regular report, about
  // 0.7 s later: it helps only within the jitter buffer's latency.
  // With SRTP, tisrtpdec comes first: nothing without the key reaches the guards (the packets
  // dropped on purpose are dropped before it, as the network would).
  d << "rtpsession name=session rtp-profile=avpf rtcp-fraction=64000 "
    << "udpsrc port=" << s.port + 1 << " caps=" << rtp_media_type(s.link, true) << " ! "
    << srtp_unprotect_step(s.link, "srtcp") << "rtptiskelrtcpguard ! session.recv_rtcp_sink "
    << "session.send_rtcp_src ! " << srtp_protect_step(s.link, "srtcp-out")
    << "udpsink host=" << s.sender << " port=" << s.port + 5 << " sync=false async=false "
    << "udpsrc port=" << s.port << " buffer-size=4194304 caps=\"" << rtp_media_type(s.link, false)
    << ",media=application,clock-rate=90000,"
       "encoding-name=X-TI-SKEL,payload=96,rtcp-fb-nack-pli=(boolean)true\" ! identity "
       "drop-probability="
    << s.drop_probability << " ! " << srtp_unprotect_step(s.link, "srtp") << "rtptiskelguard"
    << (s.retransmission ? " rtx-payload-type=97" : "") << " ! session.recv_rtp_sink "
    << "session.recv_rtp_src ! ";
  // rtprtxreceive turns retransmissions (payload type 97) back into the packets they repeat (96).
  if (s.retransmission)
    d << "rtprtxreceive payload-type-map=\"application/x-rtp-pt-map,96=(uint)97\" ! ";
  // Ask again only for packets known to be missing (a gap), not for the next packet as soon as it
  // is later than the stream's pace: a sender is late now and then, and the jitter buffer would
  // call such a packet lost and drop it when it comes.
  d << "rtpjitterbuffer latency=" << s.latency_ms
    << " do-retransmission=" << (s.retransmission ? "true" : "false") << " rtx-next-seqnum=false";
  return d.str();
}

GstElement* make_rtp_receiver(const RtpReceiverSettings& s, std::string& error) {
  std::string description;
  try {
    description = rtp_receiver_description(s);
  } catch (const core::Error& e) {
    error = e.what();
    return nullptr;
  }
  GError* err = nullptr;
  GstElement* bin = gst_parse_bin_from_description(description.c_str(), TRUE, &err);
  if (!bin || err) {
    error = "cannot make '" + description + "': " + (err ? err->message : "unknown error");
    if (err)
      g_error_free(err);
    if (bin)
      gst_object_unref(bin);
    return nullptr;
  }
  return bin;
}

}  // namespace ti::gst
