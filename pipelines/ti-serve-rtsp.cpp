// ti-serve's RTSP side (ti-serve.h): gst-rtsp-server serves rtsp://ADDRESS:PORT/site. Each
// client gets its own media (appsrc ! rtptiskelpay), fed by the hub from the join cache on, so
// that a client decodes as soon as it plays whenever it joins; the one encoder is shared. A
// client's key frame request (RTCP PLI, which rtpsession turns into an upstream force-key-unit
// event) reaches the hub from the appsrc.
#include <gst/app/gstappsrc.h>
#include <gst/rtsp-server/rtsp-server.h>
#include <gst/video/video.h>

#include <string>

#include "ti-serve.h"

namespace ti::serve {

namespace {

// A client's appsrc holds at most this much before the client counts as fallen behind.
constexpr guint64 kMaxQueuedBytes = 8u << 20;

class RtspViewer final : public Viewer {
 public:
  explicit RtspViewer(GstAppSrc* src) : src_(GST_APP_SRC(gst_object_ref(src))) {}
  ~RtspViewer() override { gst_object_unref(src_); }

  bool deliver(const codec::SharedFrame& frame, codec::SkelFrameType type) override {
    if (gst_app_src_get_current_level_bytes(src_) > kMaxQueuedBytes)
      return false;
    // The buffer shares the frame's bytes; it holds a reference until it is freed.
    auto* hold = new codec::SharedFrame(frame);
    GstBuffer* buffer = gst_buffer_new_wrapped_full(
        GST_MEMORY_FLAG_READONLY, const_cast<std::uint8_t*>(frame->data()), frame->size(), 0,
        frame->size(), hold, [](gpointer p) { delete static_cast<codec::SharedFrame*>(p); });
    if (type == codec::SkelFrameType::kDelta)
      GST_BUFFER_FLAG_SET(buffer, GST_BUFFER_FLAG_DELTA_UNIT);
    return gst_app_src_push_buffer(src_, buffer) == GST_FLOW_OK;
  }
  void end() override { gst_app_src_end_of_stream(src_); }
  const char* kind() const override { return "rtsp"; }

 private:
  GstAppSrc* src_;
};

struct MediaViewer {
  std::shared_ptr<FrameHub> hub;
  std::shared_ptr<RtspViewer> viewer;
  bool joined = false;
};

GstPadProbeReturn on_upstream_event(GstPad*, GstPadProbeInfo* info, gpointer data) {
  auto* m = static_cast<MediaViewer*>(data);
  if (gst_video_event_is_force_key_unit(GST_PAD_PROBE_INFO_EVENT(info))) {
    m->hub->key_request(m->viewer.get());
    return GST_PAD_PROBE_DROP;  // the hub answers it
  }
  return GST_PAD_PROBE_OK;
}

// The first need-data: the media plays, so the client joins (the burst of the join cache then
// gets the timestamps of now).
void on_need_data(GstAppSrc*, guint, gpointer data) {
  auto* m = static_cast<MediaViewer*>(data);
  if (m->joined)
    return;
  m->joined = true;
  m->hub->add(m->viewer);
}

void on_unprepared(GstRTSPMedia*, gpointer data) {
  auto* m = static_cast<MediaViewer*>(data);
  m->hub->remove(m->viewer.get());
}

struct FactoryContext {
  std::shared_ptr<FrameHub> hub;
};

void on_media_configure(GstRTSPMediaFactory*, GstRTSPMedia* media, gpointer data) {
  auto* ctx = static_cast<FactoryContext*>(data);
  GstElement* bin = gst_rtsp_media_get_element(media);
  GstElement* src = gst_bin_get_by_name(GST_BIN(bin), "src");
  gst_object_unref(bin);
  if (!src)
    return;
  auto* m = new MediaViewer{ctx->hub, std::make_shared<RtspViewer>(GST_APP_SRC(src)), false};
  // The media owns what its signals and probe use.
  g_object_set_data_full(G_OBJECT(media), "ti-serve-viewer", m,
                         [](gpointer p) { delete static_cast<MediaViewer*>(p); });
  g_signal_connect(src, "need-data", G_CALLBACK(on_need_data), m);
  g_signal_connect(media, "unprepared", G_CALLBACK(on_unprepared), m);
  GstPad* pad = gst_element_get_static_pad(src, "src");
  gst_pad_add_probe(pad, GST_PAD_PROBE_TYPE_EVENT_UPSTREAM, on_upstream_event, m, nullptr);
  gst_object_unref(pad);
  gst_object_unref(src);
}

}  // namespace

bool start_rtsp(const Options& o, const std::shared_ptr<FrameHub>& hub, std::string& error) {
  GstRTSPServer* server = gst_rtsp_server_new();
  gst_rtsp_server_set_address(server, o.address.c_str());
  const std::string service = std::to_string(o.rtsp_port);
  gst_rtsp_server_set_service(server, service.c_str());
  GstRTSPMountPoints* mounts = gst_rtsp_server_get_mount_points(server);
  GstRTSPMediaFactory* factory = gst_rtsp_media_factory_new();
  // max-bytes 0: the hub bounds what a client's appsrc holds (kMaxQueuedBytes).
  gst_rtsp_media_factory_set_launch(
      factory,
      "( appsrc name=src is-live=true format=time do-timestamp=true max-bytes=0 "
      "caps=application/x-ti-skel ! rtptiskelpay name=pay0 pt=96 )");
  gst_rtsp_media_factory_set_shared(factory, FALSE);
  gst_rtsp_media_factory_set_profiles(factory,
                                      GstRTSPProfile(GST_RTSP_PROFILE_AVP | GST_RTSP_PROFILE_AVPF));
  auto* ctx = new FactoryContext{hub};
  g_signal_connect_data(
      factory, "media-configure", G_CALLBACK(on_media_configure), ctx,
      [](gpointer p, GClosure*) { delete static_cast<FactoryContext*>(p); }, GConnectFlags(0));
  gst_rtsp_mount_points_add_factory(mounts, "/site", factory);
  g_object_unref(mounts);
  GError* err = nullptr;
  GSource* source = gst_rtsp_server_create_source(server, nullptr, &err);
  if (!source) {
    error = "cannot serve RTSP on " + o.address + ":" + service + ": " +
            (err ? err->message : "unknown error");
    g_clear_error(&err);
    g_object_unref(server);
    return false;
  }
  g_source_attach(source, nullptr);
  g_source_unref(source);
  // The server lives as long as the program.
  return true;
}

}  // namespace ti::serve
