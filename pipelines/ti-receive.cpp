// ti-receive: the starting point for embedding a receiving site in another media application
// (docs/embedding.md). It receives a site's skeleton-coded performer over RTP with RTCP (as
// pipelines/site-sender.sh sends it), decodes it with the project's elements inside a pipeline
// made by gst_parse_launch, takes every decoded cloud and its skeleton from an appsink, and
// prints what it got. The cloud is read from the buffer's bytes by the layout in
// docs/media-types.md; the skeleton from the TiSkeletonMeta tiskeldec attaches.
//
// Usage: ti-receive (--key-file FILE [--suite SUITE] | --insecure) [--port P] [--sender HOST]
//                   [--frames N] [--timeout SECONDS]
//   --key-file the site link's SRTP key file, the sender's (docs/security.md); --suite its suite
//              (default aes-cm-128-hmac-sha1-80)
//   --insecure receive in the clear instead (the sender sends with TI_INSECURE=1)
//   --port     RTP on P, RTCP on P + 1, RTCP reports to HOST:P + 5 (default 5000)
//   --sender   the sending site (default 127.0.0.1)
//   --frames   stop after N clouds (default 0: run until the stream ends or stalls)
//   --timeout  give up after this long without a cloud (default 10 s)
// GST_PLUGIN_PATH must point at the plugin (e.g. build/plugins).
#include <gst/app/gstappsink.h>
#include <gst/gst.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/error.h"
#include "gst/rtp_receiver.h"
#include "gst/skeleton_meta.h"

namespace {

struct Options {
  int port = 5000;
  std::string sender = "127.0.0.1";
  long frames = 0;
  double timeout_s = 10;
  ti::gst::SrtpLink link;  // no key file: in the clear, with --insecure only
  bool insecure = false;
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--insecure") {
      o.insecure = true;
      continue;
    }
    if (i + 1 >= argc)
      return false;
    const char* v = argv[++i];
    if (a == "--key-file")
      o.link.key_file = v;
    else if (a == "--suite")
      o.link.suite = v;
    else if (a == "--port")
      o.port = std::atoi(v);
    else if (a == "--sender")
      o.sender = v;
    else if (a == "--frames")
      o.frames = std::atol(v);
    else if (a == "--timeout")
      o.timeout_s = std::atof(v);
    else
      return false;
  }
  return o.port > 0 && o.port < 65530 && o.frames >= 0 && o.timeout_s > 0 &&
         o.insecure != o.link.secure();
}

// Little-endian fields of the cloud layout (docs/media-types.md, application/x-ti-cloud).
std::uint32_t u32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}
std::uint16_t u16(const std::uint8_t* p) {
  return std::uint16_t(p[0] | p[1] << 8);
}

// Prints one decoded cloud; false when its bytes do not follow the layout.
bool show(GstBuffer* buffer, long index) {
  GstMapInfo map;
  if (!gst_buffer_map(buffer, &map, GST_MAP_READ))
    return false;
  const std::uint8_t* d = map.data;
  bool ok = map.size >= 32 && std::memcmp(d, "TICL", 4) == 0 && u16(d + 4) == 1;
  if (ok) {
    const std::size_t header = u16(d + 6), n = u32(d + 12);
    const std::uint32_t flags = u32(d + 8);
    const bool clusters = flags & 1;
    ok = header >= 32 && (flags & ~1u) == 0 && map.size == header + n * (clusters ? 16 : 15);
    if (ok) {
      // The mean position and colour (floats copied out: the array need not be aligned).
      double mean[3] = {0, 0, 0}, rgb[3] = {0, 0, 0};
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
          float v;
          std::memcpy(&v, d + header + 12 * i + 4 * std::size_t(c), 4);
          mean[c] += v;
          rgb[c] += d[header + 12 * n + 3 * i + std::size_t(c)];
        }
      const double k = n ? 1.0 / double(n) : 0;
      std::printf(
          "cloud %ld at %.3f s: %zu points, centre (%.3f, %.3f, %.3f) m, mean colour "
          "(%.0f, %.0f, %.0f)",
          index, double(GST_BUFFER_PTS(buffer)) / GST_SECOND, n, mean[0] * k, mean[1] * k,
          mean[2] * k, rgb[0] * k, rgb[1] * k, rgb[2] * k);
      const ti::gst::SkeletonFit* fit = ti::gst::get_skeleton_meta(buffer);
      if (fit && !fit->joint_positions_m.empty()) {
        const Eigen::Vector3d& root = fit->joint_positions_m.front();
        std::printf("; skeleton of %d links (%s), root joint at (%.3f, %.3f, %.3f) m",
                    fit->skeleton->size(), fit->state.c_str(), root.x(), root.y(), root.z());
      }
      std::printf("%s\n",
                  GST_BUFFER_FLAG_IS_SET(buffer, GST_BUFFER_FLAG_DISCONT) ? " (after a gap)" : "");
    }
  }
  gst_buffer_unmap(buffer, &map);
  return ok;
}

}  // namespace

// Long as one piece: the embedding example (docs/embedding.md) reads top to bottom.
int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: ti-receive (--key-file FILE [--suite SUITE] | --insecure) [--port P] "
                 "[--sender HOST] [--frames N] [--timeout SECONDS]\n"
                 "  the site link is SRTP with the sender's key file (docs/security.md); "
                 "--insecure receives in the clear\n");
    return 2;
  }
  if (o.insecure)
    std::fprintf(stderr, "ti-receive: --insecure: receiving IN THE CLEAR, unauthenticated\n");
  // The site receiver of lib/gst/rtp_receiver.h (rtptiskelguard, rtpsession, rtprtxreceive,
  // rtpjitterbuffer; docs/embedding.md writes it out), then the depayloader and the decoder. A
  // network receiver never gives up on corrupt frames (max-errors=-1): anyone can send them. The
  // frames wait for the decoder in a bounded queue that drops the oldest when full.
  ti::gst::RtpReceiverSettings settings;
  settings.port = o.port;
  settings.sender = o.sender;
  settings.latency_ms = 200;
  settings.link = o.link;
  std::string description;
  try {
    description =
        ti::gst::rtp_receiver_description(settings) +
        " ! rtptiskeldepay ! queue leaky=downstream max-size-buffers=30 max-size-bytes=4194304 "
        "max-size-time=0 ! tiskeldec max-errors=-1 ! appsink name=clouds sync=false max-buffers=8";
  } catch (const ti::core::Error& e) {
    std::fprintf(stderr, "ti-receive: %s\n", e.what());
    return 2;
  }
  GError* error = nullptr;
  GstElement* pipeline = gst_parse_launch(description.c_str(), &error);
  if (!pipeline) {
    std::fprintf(stderr, "ti-receive: cannot make the pipeline: %s\n",
                 error ? error->message : "unknown error");
    g_clear_error(&error);
    return 1;
  }
  GstElement* sink = gst_bin_get_by_name(GST_BIN(pipeline), "clouds");
  GstBus* bus = gst_element_get_bus(pipeline);
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  std::printf("ti-receive: listening on port %d for %s\n", o.port, o.sender.c_str());
  long got = 0;
  int status = 0;
  gint64 last = g_get_monotonic_time();
  while (o.frames == 0 || got < o.frames) {
    if (GstMessage* m = gst_bus_pop_filtered(
            bus, GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_EOS | GST_MESSAGE_WARNING))) {
      const bool error = GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR;
      if (GST_MESSAGE_TYPE(m) != GST_MESSAGE_EOS) {
        GError* e = nullptr;
        if (error)
          gst_message_parse_error(m, &e, nullptr);
        else
          gst_message_parse_warning(m, &e, nullptr);
        std::fprintf(stderr, "ti-receive: %s from %s: %s\n", error ? "error" : "warning",
                     GST_OBJECT_NAME(GST_MESSAGE_SRC(m)), e->message);
        g_error_free(e);
      }
      const bool end = GST_MESSAGE_TYPE(m) != GST_MESSAGE_WARNING;
      gst_message_unref(m);
      if (end) {
        status = error ? 1 : 0;
        break;
      }
    }
    GstSample* sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), GST_SECOND / 10);
    if (!sample) {
      if (double(g_get_monotonic_time() - last) * 1e-6 > o.timeout_s) {
        std::fprintf(stderr, "ti-receive: no cloud for %.0f s; giving up after %ld\n", o.timeout_s,
                     got);
        status = got > 0 ? 0 : 1;
        break;
      }
      continue;
    }
    last = g_get_monotonic_time();
    if (!show(gst_sample_get_buffer(sample), got)) {
      std::fprintf(stderr, "ti-receive: cloud %ld does not follow the layout\n", got);
      status = 1;
      gst_sample_unref(sample);
      break;
    }
    ++got;
    gst_sample_unref(sample);
  }
  std::printf("ti-receive: %ld clouds\n", got);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(bus);
  gst_object_unref(sink);
  gst_object_unref(pipeline);
  return status;
}
