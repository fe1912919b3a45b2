// H.264 through GStreamer's x264enc and avdec_h264 as a baseline (cloud_codec.h): what a video
// codec makes of the clusters' maps. The 12 clusters' 320x240 maps are tiled 4 x 3 into two
// 1280x720 videos, one of colour (I420) and one of depth, each coded at a constant quantiser with
// x264's zero-latency tuning (no B-frames, no look-ahead: one frame in, one out), decoded, and
// fused again.
//
// Depth to 8 or 10 bits: inverse depth between near 0.8 m and far 4 m (titrinocular's range),
// linearly to the codes [G, 2^bits - 1] with a guard band G = 2^bits / 16 (16 or 64); code 0 is
// no depth, and a decoded code below G / 2 is no depth again (the guard keeps coding noise around
// the silhouettes from turning into points at 4 m). One code step is (1 / 0.8 - 1 / 4) /
// (2^bits - 1 - G) of inverse depth, 1/239 per metre at 8 bits (about 26 mm at 2.5 m) and 1/959
// at 10 bits (about 6.5 mm). The chroma of the depth video is
// constant.
#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <gst/video/video.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "cloud_codec.h"

namespace ti::bench {
namespace {

constexpr int kCols = 4, kRows = 3, kTileW = 320, kTileH = 240;
constexpr int kW = kCols * kTileW, kH = kRows * kTileH;
constexpr double kNear = 0.8, kFar = 4.0;

// A pipeline appsrc ! ... ! appsink run one buffer at a time.
class Pipe {
 public:
  Pipe(const std::string& caps, const std::string& chain) {
    GError* err = nullptr;
    const std::string d = "appsrc name=src format=time caps=\"" + caps + "\" ! " + chain +
                          " ! appsink name=sink sync=false wait-on-eos=false";
    pipeline_ = gst_parse_launch(d.c_str(), &err);
    if (err) {
      const std::string m = err->message;
      g_error_free(err);
      throw std::runtime_error("H.264 baseline: cannot build '" + d + "': " + m);
    }
    src_ = gst_bin_get_by_name(GST_BIN(pipeline_), "src");
    sink_ = gst_bin_get_by_name(GST_BIN(pipeline_), "sink");
    gst_element_set_state(pipeline_, GST_STATE_PLAYING);
  }
  ~Pipe() {
    gst_element_set_state(pipeline_, GST_STATE_NULL);
    gst_object_unref(src_);
    gst_object_unref(sink_);
    gst_object_unref(pipeline_);
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;

  // Pushes `data` as one buffer with the frame's timestamp and returns the one buffer out.
  std::vector<std::uint8_t> run(const std::vector<std::uint8_t>& data, GstCaps** out_caps) {
    GstBuffer* b = gst_buffer_new_allocate(nullptr, data.size(), nullptr);
    gst_buffer_fill(b, 0, data.data(), data.size());
    GST_BUFFER_PTS(b) = gst_util_uint64_scale(GST_SECOND, frame_, 15);
    GST_BUFFER_DURATION(b) = GST_SECOND / 15;
    ++frame_;
    if (gst_app_src_push_buffer(GST_APP_SRC(src_), b) != GST_FLOW_OK)
      throw std::runtime_error("H.264 baseline: the pipeline refused a buffer");
    GstSample* s = gst_app_sink_try_pull_sample(GST_APP_SINK(sink_), 20 * GST_SECOND);
    if (!s) {
      GstBus* bus = gst_element_get_bus(pipeline_);
      GstMessage* m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
      std::string why = "no output within 20 s";
      if (m) {
        GError* e = nullptr;
        gst_message_parse_error(m, &e, nullptr);
        why = e->message;
        g_error_free(e);
        gst_message_unref(m);
      }
      gst_object_unref(bus);
      throw std::runtime_error("H.264 baseline: " + why);
    }
    GstBuffer* out = gst_sample_get_buffer(s);
    std::vector<std::uint8_t> bytes(gst_buffer_get_size(out));
    gst_buffer_extract(out, 0, bytes.data(), bytes.size());
    if (out_caps)
      *out_caps = gst_caps_ref(gst_sample_get_caps(s));
    gst_sample_unref(s);
    return bytes;
  }

 private:
  GstElement* pipeline_ = nullptr;
  GstElement *src_ = nullptr, *sink_ = nullptr;
  guint64 frame_ = 0;
};

class H264Codec : public CloudCodec {
 public:
  // A constant quantiser, or (colour_kbps > 0) each video at its own constant bitrate.
  H264Codec(std::vector<const fusion::BackProjection*> projections, std::vector<std::uint8_t> ids,
            fusion::FusionSettings settings, int quantiser, int depth_bits, int colour_kbps = 0,
            int depth_kbps = 0)
      : receiver_(std::move(projections), std::move(ids), settings),
        q_(quantiser),
        bits_(depth_bits),
        colour_kbps_(colour_kbps),
        depth_kbps_(depth_kbps) {
    if (receiver_.projections().size() != std::size_t(kCols * kRows))
      throw std::invalid_argument("H.264 baseline: tiles 12 clusters");
    for (const auto* p : receiver_.projections())
      if (p->camera().width != kTileW || p->camera().height != kTileH)
        throw std::invalid_argument("H.264 baseline: tiles 320x240 maps");
    auto x264 = [&](int kbps) {
      const std::string rate = kbps > 0 ? "pass=cbr bitrate=" + std::to_string(kbps)
                                        : "pass=quant quantizer=" + std::to_string(q_);
      return "x264enc " + rate +
             " speed-preset=faster tune=zerolatency key-int-max=30 ! "
             "video/x-h264,stream-format=byte-stream";
    };
    const std::string fmt = bits_ == 10 ? "I420_10LE" : "I420";
    colour_enc_ =
        std::make_unique<Pipe>("video/x-raw,format=RGB,width=1280,height=720,framerate=15/1",
                               "videoconvert ! video/x-raw,format=I420 ! " + x264(colour_kbps_));
    depth_enc_ = std::make_unique<Pipe>(
        "video/x-raw,format=" + fmt + ",width=1280,height=720,framerate=15/1", x264(depth_kbps_));
    const std::string dec = "h264parse ! avdec_h264 max-threads=1";
    colour_dec_ = std::make_unique<Pipe>("video/x-h264,stream-format=byte-stream,alignment=au",
                                         dec + " ! videoconvert ! video/x-raw,format=RGB");
    depth_dec_ = std::make_unique<Pipe>("video/x-h264,stream-format=byte-stream,alignment=au",
                                        dec + " ! video/x-raw,format=" + fmt);
  }
  // One series per depth bit depth (the plot draws a line per name).
  std::string name() const override {
    if (colour_kbps_ == 0)
      return "H.264 (x264), " + std::to_string(bits_) + "-bit depth";
    // One series per split of the rate (short: the plot's legend).
    const int share = int(std::lround(100.0 * depth_kbps_ / (colour_kbps_ + depth_kbps_)));
    return "H.264 CBR, " + std::to_string(share) + " % on depth";
  }
  std::string setting() const override {
    if (colour_kbps_ > 0)
      return std::to_string(colour_kbps_ + depth_kbps_) + " kbit/s (colour " +
             std::to_string(colour_kbps_) + ", depth " + std::to_string(depth_kbps_) + ")";
    return "quantiser " + std::to_string(q_);
  }

  // The colour stream's bytes after a 4-byte length, then the depth stream's.
  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    if (frame.clusters.size() != std::size_t(kCols * kRows))
      throw std::invalid_argument("H.264 baseline: tiles 12 clusters' maps");
    for (const core::RgbdFrame& f : frame.clusters)
      if (f.width() != kTileW || f.height() != kTileH)
        throw std::invalid_argument("H.264 baseline: tiles 320x240 maps");
    std::vector<std::uint8_t> colour(std::size_t(kW) * kH * 3, 0);
    const int max = (1 << bits_) - 1, guard = (1 << bits_) / 16;
    const std::size_t bps = bits_ == 10 ? 2 : 1;
    // I420: Y, then U and V at quarter size.
    std::vector<std::uint8_t> depth(bps * std::size_t(kW) * kH * 3 / 2, 0);
    for (std::size_t c = 0; c < frame.clusters.size(); ++c) {
      const core::RgbdFrame& f = frame.clusters[c];
      const int x0 = int(c % kCols) * kTileW, y0 = int(c / kCols) * kTileH;
      for (int y = 0; y < kTileH; ++y)
        for (int x = 0; x < kTileW; ++x) {
          const std::size_t o = std::size_t(y0 + y) * kW + std::size_t(x0 + x);
          const cv::Vec3b rgb = f.colour.at<cv::Vec3b>(y, x);
          colour[3 * o] = rgb[0];
          colour[3 * o + 1] = rgb[1];
          colour[3 * o + 2] = rgb[2];
          const std::uint16_t mm = f.depth_mm.at<std::uint16_t>(y, x);
          int v = 0;
          if (mm > 0) {
            const double inv = std::clamp(1000.0 / mm, 1 / kFar, 1 / kNear);
            v = guard + int(std::lround((max - guard) * (inv - 1 / kFar) / (1 / kNear - 1 / kFar)));
          }
          if (bps == 2) {
            const std::uint16_t w = std::uint16_t(v);
            std::memcpy(&depth[2 * o], &w, 2);
          } else {
            depth[o] = std::uint8_t(v);
          }
        }
    }
    // Neutral chroma.
    const std::size_t luma = std::size_t(kW) * kH;
    for (std::size_t i = luma; i < luma * 3 / 2; ++i) {
      if (bps == 2) {
        const std::uint16_t w = 512;
        std::memcpy(&depth[2 * i], &w, 2);
      } else {
        depth[i] = 128;
      }
    }
    const std::vector<std::uint8_t> a = colour_enc_->run(colour, nullptr);
    const std::vector<std::uint8_t> b = depth_enc_->run(depth, nullptr);
    std::vector<std::uint8_t> out(4);
    const std::uint32_t n = std::uint32_t(a.size());
    std::memcpy(out.data(), &n, 4);
    out.insert(out.end(), a.begin(), a.end());
    out.insert(out.end(), b.begin(), b.end());
    return out;
  }

  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    std::uint32_t n = 0;
    if (bytes.size() < 4)
      throw std::runtime_error("H.264 baseline: truncated");
    std::memcpy(&n, bytes.data(), 4);
    if (4 + std::size_t(n) > bytes.size())
      throw std::runtime_error("H.264 baseline: truncated");
    GstCaps* cc = nullptr;
    GstCaps* dc = nullptr;
    const std::vector<std::uint8_t> colour =
        colour_dec_->run({bytes.begin() + 4, bytes.begin() + 4 + n}, &cc);
    const std::vector<std::uint8_t> depth =
        depth_dec_->run({bytes.begin() + 4 + n, bytes.end()}, &dc);
    GstVideoInfo ci, di;
    gst_video_info_from_caps(&ci, cc);
    gst_video_info_from_caps(&di, dc);
    gst_caps_unref(cc);
    gst_caps_unref(dc);
    const int max = (1 << bits_) - 1, guard = (1 << bits_) / 16;
    const int cstride = GST_VIDEO_INFO_PLANE_STRIDE(&ci, 0);
    const int dstride = GST_VIDEO_INFO_PLANE_STRIDE(&di, 0);
    std::vector<core::RgbdFrame> frames;
    for (std::size_t c = 0; c < receiver_.projections().size(); ++c) {
      core::RgbdFrame f(kTileW, kTileH);
      const int x0 = int(c % kCols) * kTileW, y0 = int(c / kCols) * kTileH;
      for (int y = 0; y < kTileH; ++y)
        for (int x = 0; x < kTileW; ++x) {
          const std::uint8_t* rgb =
              &colour[std::size_t(y0 + y) * cstride + 3 * std::size_t(x0 + x)];
          f.colour.at<cv::Vec3b>(y, x) = {rgb[0], rgb[1], rgb[2]};
          int v = 0;
          if (bits_ == 10) {
            std::uint16_t w = 0;
            std::memcpy(&w, &depth[std::size_t(y0 + y) * dstride + 2 * std::size_t(x0 + x)], 2);
            v = w;
          } else {
            v = depth[std::size_t(y0 + y) * dstride + std::size_t(x0 + x)];
          }
          if (v < guard / 2)
            continue;
          const double inv = 1 / kFar + double(v - guard) / (max - guard) * (1 / kNear - 1 / kFar);
          f.depth_mm.at<std::uint16_t>(y, x) =
              std::uint16_t(std::clamp(std::lround(1000.0 / std::max(inv, 1 / kFar)), 1L, 65535L));
        }
      frames.push_back(std::move(f));
    }
    return receiver_.fuse(frames);
  }

 private:
  ReceiverFusion receiver_;
  int q_, bits_, colour_kbps_, depth_kbps_;
  std::unique_ptr<Pipe> colour_enc_, depth_enc_, colour_dec_, depth_dec_;
};

}  // namespace

std::unique_ptr<CloudCodec> make_h264(std::vector<const fusion::BackProjection*> projections,
                                      std::vector<std::uint8_t> cluster_ids,
                                      fusion::FusionSettings settings, int quantiser,
                                      int depth_bits) {
  return std::make_unique<H264Codec>(std::move(projections), std::move(cluster_ids),
                                     std::move(settings), quantiser, depth_bits);
}

std::unique_ptr<CloudCodec> make_h264_at_rate(
    std::vector<const fusion::BackProjection*> projections, std::vector<std::uint8_t> cluster_ids,
    fusion::FusionSettings settings, int colour_kbps, int depth_kbps, int depth_bits) {
  return std::make_unique<H264Codec>(std::move(projections), std::move(cluster_ids),
                                     std::move(settings), 0, depth_bits, colour_kbps, depth_kbps);
}

}  // namespace ti::bench
