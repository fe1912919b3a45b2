#include "rtp_receiver.h"

#include <sstream>

namespace ti::gst {
namespace {

// rtprtxreceive turns retransmissions (payload type 97) back into the packets they repeat (96);
// its map goes from the original payload type to the retransmission one.
GstElement* make_rtx_receiver(GstElement*, guint session, gpointer) {
  GstElement* rtx = gst_element_factory_make("rtprtxreceive", nullptr);
  if (!rtx)
    return nullptr;
  GstStructure* map =
      gst_structure_new("application/x-rtp-pt-map", "96", G_TYPE_UINT, 97u, nullptr);
  g_object_set(rtx, "payload-type-map", map, nullptr);
  gst_structure_free(map);
  GstElement* bin = gst_bin_new(nullptr);
  gst_bin_add(GST_BIN(bin), rtx);
  for (const char* name : {"sink", "src"}) {
    GstPad* pad = gst_element_get_static_pad(rtx, name);
    const std::string ghost = std::string(name) + "_" + std::to_string(session);
    gst_element_add_pad(bin, gst_ghost_pad_new(ghost.c_str(), pad));
    gst_object_unref(pad);
  }
  return bin;
}

// Ask again only for packets known to be missing (a gap), not for the next packet as soon as it
// is later than the stream's pace: a sender is late now and then, and the jitter buffer would
// call such a packet lost and drop it when it comes.
void on_new_jitterbuffer(GstElement*, GstElement* jitterbuffer, guint, guint, gpointer) {
  g_object_set(jitterbuffer, "rtx-next-seqnum", FALSE, nullptr);
}

// The stream's pad appears with its first packet; the first stream is the one passed on.
void on_pad_added(GstElement*, GstPad* pad, gpointer ghost) {
  if (!g_str_has_prefix(GST_PAD_NAME(pad), "recv_rtp_src_"))
    return;
  GstPad* target = gst_ghost_pad_get_target(GST_GHOST_PAD(ghost));
  if (target)
    gst_object_unref(target);
  else
    gst_ghost_pad_set_target(GST_GHOST_PAD(ghost), pad);
}

GstElement* part(GstBin* bin, const std::string& description, std::string& error) {
  GError* err = nullptr;
  GstElement* e = gst_parse_bin_from_description(description.c_str(), TRUE, &err);
  if (!e || err) {
    error = "cannot make '" + description + "': " + (err ? err->message : "unknown error");
    if (err)
      g_error_free(err);
    if (e)
      gst_object_unref(e);
    return nullptr;
  }
  gst_bin_add(bin, e);
  return e;
}

}  // namespace

GstElement* make_rtp_receiver(const RtpReceiverSettings& s, std::string& error) {
  GstElement* rb = gst_element_factory_make("rtpbin", nullptr);
  if (!rb) {
    error = "no rtpbin (gstreamer1.0-plugins-good)";
    return nullptr;
  }
  GstElement* bin = gst_bin_new(nullptr);
  gst_bin_add(GST_BIN(bin), rb);
  g_object_set(rb, "latency", guint(s.latency_ms), "do-retransmission", gboolean(s.retransmission),
               nullptr);
  gst_util_set_object_arg(G_OBJECT(rb), "rtp-profile", "avpf");
  if (s.retransmission) {
    g_signal_connect(rb, "request-aux-receiver", G_CALLBACK(make_rtx_receiver), nullptr);
    g_signal_connect(rb, "new-jitterbuffer", G_CALLBACK(on_new_jitterbuffer), nullptr);
  }
  std::ostringstream rtp_in, rtcp_in, rtcp_out;
  rtp_in << "udpsrc port=" << s.port
         << " buffer-size=4194304 caps=\"application/x-rtp,media=application,clock-rate=90000,"
            "encoding-name=X-TI-SKEL,payload=96,rtcp-fb-nack-pli=(boolean)true\" ! identity "
            "drop-probability="
         << s.drop_probability;
  rtcp_in << "udpsrc port=" << s.port + 1;
  rtcp_out << "udpsink host=" << s.sender << " port=" << s.port + 5 << " sync=false async=false";
  GstElement* in = part(GST_BIN(bin), rtp_in.str(), error);
  GstElement* rtcp = in ? part(GST_BIN(bin), rtcp_in.str(), error) : nullptr;
  GstElement* back = rtcp ? part(GST_BIN(bin), rtcp_out.str(), error) : nullptr;
  if (!back || !gst_element_link_pads(in, "src", rb, "recv_rtp_sink_0") ||
      !gst_element_link_pads(rtcp, "src", rb, "recv_rtcp_sink_0") ||
      !gst_element_link_pads(rb, "send_rtcp_src_0", back, "sink")) {
    if (error.empty())
      error = "cannot link rtpbin";
    gst_object_unref(bin);
    return nullptr;
  }
  // A request for a lost packet (RTCP NACK) goes out early only once per regular RTCP interval,
  // which rtpsession derives from the RTCP bandwidth (by default a share of the RTP rate: about
  // 0.7 s here). It helps only within the jitter buffer's latency, so the receiver may spend up to
  // 64 kB/s on RTCP (a few kbit/s in practice).
  GstElement* session = nullptr;
  g_signal_emit_by_name(rb, "get-session", 0u, &session);
  if (session) {
    g_object_set(session, "rtcp-fraction", 64000.0, nullptr);
    gst_object_unref(session);
  }
  GstPad* ghost = gst_ghost_pad_new_no_target("src", GST_PAD_SRC);
  gst_element_add_pad(bin, ghost);
  g_signal_connect(rb, "pad-added", G_CALLBACK(on_pad_added), ghost);
  return bin;
}

}  // namespace ti::gst
