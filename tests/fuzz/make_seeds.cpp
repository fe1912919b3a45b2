// Writes the fuzz targets' generated seeds with the project's own writers and encoders
// (tests/fuzz/make_corpus.sh runs it; the seeds are in the tree, so only a change of a format
// needs it again).
//
//   make_seeds CORPUS_DIR CAPTURE_DIR
//
// CAPTURE_DIR holds what make_corpus.sh captured from the elements: ply/*.ply (tiplyenc),
// rgbd/*.bin (tirgbdenc payloads, 64x48, of which the seeds take the middle 32x24), skel/*.bin
// (tiskelenc frames) and rtp.bin (rtptiskelpay's packets framed by rtpstreampay: a 2-byte
// big-endian length before each). Each seed is written to CORPUS_DIR/<target>/<name>, in the input
// format of the target's file comment.
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "codec/rgbd_rlez.h"
#include "core/error.h"
#include "core/rig.h"
#include "gst/calibration_string.h"
#include "gst/caps.h"
#include "gst/cloud_layout.h"
#include "gst/media_types.h"
#include "io/file.h"
#include "io/ply.h"
#include "io/rig_file.h"
#include "io/skeleton_file.h"
#include "studio/performer_skeleton.h"
#include "studio/studio_rig.h"
#include "studio/tai_chi.h"

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

namespace {

fs::path corpus;

void write_seed(const std::string& target, const std::string& name, const Bytes& bytes) {
  fs::create_directories(corpus / target);
  std::ofstream out(corpus / target / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out)
    throw ti::core::Error("cannot write " + (corpus / target / name).string());
}

Bytes with_selector(std::uint8_t selector, const std::string& text) {
  Bytes b{selector};
  b.insert(b.end(), text.begin(), text.end());
  return b;
}

Bytes read_bytes(const fs::path& path) {
  const std::string s = ti::io::read_file(path, "capture");
  return Bytes(s.begin(), s.end());
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void put_le(Bytes& b, std::uint32_t v, int n) {
  for (int i = 0; i < n; ++i)
    b.push_back(std::uint8_t(v >> (8 * i)));
}

// A two-cluster rig with every optional field: trigger, GUIDs, workspace.
ti::core::Rig small_rig() {
  ti::core::Rig rig = ti::studio::make_studio_rig({.width = 64, .height = 48, .clusters = 2});
  rig.clusters[0].trigger = ti::core::Trigger{0, 3};
  rig.clusters[0].guids = {"00b09d0100a01a01", "00b09d0100a01a02", "00b09d0100a01a03",
                           "00b09d0100a01a04"};
  rig.workspace = ti::core::Workspace{{-1, 0, -1}, {1, 2.5, 1}};
  return rig;
}

void documents() {
  const ti::core::Rig rig = small_rig();
  const std::string yaml = ti::io::rig_to_yaml(rig);
  write_seed("fuzz_documents", "rig-two-clusters.yaml", with_selector(0, yaml));
  ti::core::Rig bare = rig;
  bare.clusters.resize(1);
  bare.clusters[0].trigger.reset();
  bare.clusters[0].guids = {};
  bare.workspace.reset();
  write_seed("fuzz_documents", "rig-bare.yaml", with_selector(0, ti::io::rig_to_yaml(bare)));
  const ti::core::Skeleton skeleton = ti::studio::performer_skeleton();
  const std::string json = ti::io::write_skeleton_json(skeleton);
  write_seed("fuzz_documents", "skeleton-performer.json", with_selector(1, json));
  const ti::studio::TaiChiMotion motion(skeleton);
  write_seed("fuzz_documents", "pose-tai-chi.json",
             with_selector(2, ti::io::write_pose_json(skeleton, motion.pose_at(2.0))));
  write_seed("fuzz_documents", "pose-rest.json",
             with_selector(2, ti::io::write_pose_json(skeleton, ti::core::Pose::rest(skeleton))));
  write_seed("fuzz_documents", "nesting-json.json", with_selector(3, json));
  write_seed("fuzz_documents", "nesting-yaml.yaml", with_selector(7, yaml));
}

void calibration() {
  const ti::core::Rig rig = small_rig();
  const ti::core::Cluster& cluster = rig.clusters[0];
  write_seed("fuzz_calibration", "camera.txt",
             with_selector(0, ti::gst::format_calibration(cluster.cameras[0])));
  write_seed("fuzz_calibration", "workspace.txt",
             with_selector(1, ti::gst::format_workspace(*rig.workspace)));
  ti::gst::ClusterStreamInfo info;
  info.width = cluster.cameras[0].width;
  info.height = cluster.cameras[0].height;
  info.framerate = {15, 1};
  info.cluster = cluster;
  info.workspace = rig.workspace;
  GstCaps* caps = ti::gst::make_cluster_caps(ti::gst::kRgbdRlezMediaType, info);
  gchar* text = gst_caps_to_string(caps);
  write_seed("fuzz_calibration", "cluster-caps.txt", with_selector(2, text));
  g_free(text);
  gst_caps_unref(caps);
  caps = gst_caps_new_empty_simple(ti::gst::kCloudMediaType);
  ti::gst::set_cluster_views(caps, rig.clusters);
  text = gst_caps_to_string(caps);
  write_seed("fuzz_calibration", "cloud-views-caps.txt", with_selector(2, text));
  g_free(text);
  gst_caps_unref(caps);
}

// The studio's clouds cut to 40 points, in every format, with and without cluster indices.
void ply(const fs::path& dir) {
  const Bytes file = read_bytes(files_in(dir).front());
  const auto read = ti::io::read_ply(file, true);
  if (read.status != ti::io::PlyStatus::kComplete)
    throw ti::core::Error("capture: the PLY file does not read: " + read.error);
  ti::core::PointCloud cloud = read.cloud;
  cloud.resize(std::min<std::size_t>(cloud.size(), 40));
  const struct {
    ti::io::PlyFormat format;
    const char* name;
  } formats[] = {{ti::io::PlyFormat::kAscii, "ascii"},
                 {ti::io::PlyFormat::kBinaryLittleEndian, "binary-le"},
                 {ti::io::PlyFormat::kBinaryBigEndian, "binary-be"}};
  for (const auto& f : formats)
    for (bool cluster : {true, false})
      write_seed("fuzz_ply",
                 std::string("studio-40-") + f.name + (cluster ? "-cluster" : "") + ".ply",
                 ti::io::write_ply(cloud, {f.format, cluster, "studio cloud, 40 points"}));
  // The same cloud as an application/x-ti-cloud buffer, with and without cluster indices.
  for (bool cluster : {true, false}) {
    ti::core::PointCloud c = cloud;
    c.set_has_cluster(cluster);
    Bytes buffer(ti::gst::cloud_layout_bytes(c.size(), cluster));
    ti::gst::write_cloud_layout(c, buffer);
    write_seed("fuzz_cloud_layout", cluster ? "studio-40-cluster.bin" : "studio-40.bin", buffer);
  }
}

// The inflated body of a payload (what follows the header).
Bytes body_of(const Bytes& payload) {
  const auto header = ti::codec::parse_rgbd_rlez_header(payload);
  Bytes body(header.body_size);
  uLongf n = uLongf(body.size());
  if (uncompress(body.data(), &n, payload.data() + ti::codec::kRgbdRlezHeaderSize,
                 uLong(payload.size() - ti::codec::kRgbdRlezHeaderSize)) != Z_OK ||
      n != body.size())
    throw ti::core::Error("capture: a payload does not inflate");
  return body;
}

// The middle 32 x 24 of a 64 x 48 studio frame.
ti::core::RgbdFrame crop_of(const Bytes& payload) {
  const ti::core::RgbdFrame full = ti::codec::decode_rgbd_rlez(payload, 64, 48);
  ti::core::RgbdFrame crop;
  crop.depth_mm = full.depth_mm(cv::Rect(16, 12, 32, 24)).clone();
  crop.colour = full.colour(cv::Rect(16, 12, 32, 24)).clone();
  return crop;
}

void rgbd(const fs::path& dir) {
  std::vector<Bytes> payloads;  // the middle of each studio frame, encoded
  for (const fs::path& p : files_in(dir))
    payloads.push_back(ti::codec::encode_rgbd_rlez(crop_of(read_bytes(p))));
  const int w = 32, h = 24;
  // fuzz_rgbd_stream: the frames as they came, then a stream that mixes payloads, bodies, fresh
  // and strided output frames and the encoder's settings.
  Bytes stream;
  for (const Bytes& p : payloads) {
    stream.insert(stream.end(), {0, std::uint8_t(w), std::uint8_t(h)});
    put_le(stream, std::uint32_t(p.size()), 4);
    stream.insert(stream.end(), p.begin(), p.end());
  }
  write_seed("fuzz_rgbd_stream", "studio-32x24-frames.bin", stream);
  stream.clear();
  const std::uint8_t controls[] = {0x00, 0x10, 0x01 | 0x02, 0x08 | 0x20 | 0x40, 0x00};
  for (std::size_t i = 0; i < std::size(controls); ++i) {
    const Bytes& p = payloads[i % payloads.size()];
    const Bytes bytes = controls[i] & 1 ? body_of(p) : p;
    stream.insert(stream.end(), {controls[i], std::uint8_t(w), std::uint8_t(h)});
    put_le(stream, std::uint32_t(bytes.size()), 4);
    stream.insert(stream.end(), bytes.begin(), bytes.end());
  }
  write_seed("fuzz_rgbd_stream", "studio-32x24-mixed.bin", stream);

  // fuzz_rgbd_rlez takes frames of at most 32 x 32: the top left 32 x 24 of a studio frame, as a
  // payload (mode 0), as a body (mode 1) and as a frame description (mode 2).
  const Bytes& payload = payloads.front();
  const ti::core::RgbdFrame crop = ti::codec::decode_rgbd_rlez(payload, w, h);
  Bytes seed = {0, 31, 23};
  seed.insert(seed.end(), payload.begin(), payload.end());
  write_seed("fuzz_rgbd_rlez", "studio-32x24-payload.bin", seed);
  const auto header = ti::codec::parse_rgbd_rlez_header(payload);
  const Bytes body = body_of(payload);
  seed = {1,
          31,
          23,
          header.flags,
          std::uint8_t(header.depth_pixels),
          std::uint8_t(header.depth_pixels >> 8),
          1};
  seed.insert(seed.end(), body.begin(), body.end());
  write_seed("fuzz_rgbd_rlez", "studio-32x24-body.bin", seed);
  seed = {2, 31, 23};
  for (int y = 0; y < crop.height(); ++y)
    for (int x = 0; x < crop.width(); ++x) {
      const std::uint16_t d = crop.depth_mm.at<std::uint16_t>(y, x);
      const cv::Vec3b c = crop.colour.at<cv::Vec3b>(y, x);
      seed.push_back(std::uint8_t((d ? 1 : 0) | 2));
      if (d)
        seed.insert(seed.end(), {std::uint8_t(d), std::uint8_t(d >> 8)});
      seed.insert(seed.end(), {c[0], c[1], c[2]});
    }
  write_seed("fuzz_rgbd_rlez", "studio-32x24-frame.bin", seed);
}

void skel(const fs::path& dir) {
  // The stream as encoded (resealing off and on; upsample 1).
  const std::vector<fs::path> files = files_in(dir);
  for (std::uint8_t reseal : {0, 1}) {
    Bytes seed{reseal};
    for (const fs::path& p : files) {
      const Bytes frame = read_bytes(p);
      put_le(seed, std::uint32_t(frame.size()), 4);
      seed.insert(seed.end(), frame.begin(), frame.end());
    }
    write_seed("fuzz_skel", reseal ? "studio-stream-resealed.bin" : "studio-stream.bin", seed);
  }
  // The key frame alone, resealed, decoded with upsample 1 and with the default 2 (the first
  // byte's bits 1-2).
  const Bytes key = read_bytes(files.front());
  for (std::uint8_t first : {1, 3}) {
    Bytes seed{first};
    put_le(seed, std::uint32_t(key.size()), 4);
    seed.insert(seed.end(), key.begin(), key.end());
    write_seed("fuzz_skel", first == 1 ? "studio-key-frame.bin" : "studio-key-frame-upsample-2.bin",
               seed);
  }
}

void rtp(const fs::path& file) {
  // rtpstreampay's framing undone; every packet's payload after its RTP header, with the step of
  // its RTP timestamp from the packet before.
  const Bytes in = read_bytes(file);
  struct Packet {
    std::uint32_t timestamp;
    Bytes payload;
  };
  std::vector<Packet> packets;
  for (std::size_t at = 0; at + 2 <= in.size();) {
    const std::size_t n = std::size_t(in[at] << 8 | in[at + 1]);
    at += 2;
    if (n < 12 || at + n > in.size())
      throw ti::core::Error("capture: a broken RTP stream");
    const std::uint8_t* p = in.data() + at;
    const std::size_t header = 12 + 4 * std::size_t(p[0] & 0x0f);
    const std::uint32_t ts = std::uint32_t(p[4]) << 24 | p[5] << 16 | p[6] << 8 | p[7];
    packets.push_back({ts, Bytes(p + header, p + n)});
    at += n;
  }
  // The whole stream; then the same with the second packet lost (DISCONT on the third).
  for (bool lose : {false, true}) {
    Bytes seed;
    std::uint32_t last = packets.front().timestamp;
    for (std::size_t i = 0; i < packets.size(); ++i) {
      if (lose && i == 1)
        continue;
      const Packet& pk = packets[i];
      seed.push_back(lose && i == 2 ? 1 : 0);
      put_le(seed, std::uint16_t(pk.timestamp - last), 2);
      put_le(seed, std::uint32_t(pk.payload.size()), 2);
      seed.insert(seed.end(), pk.payload.begin(), pk.payload.end());
      last = pk.timestamp;
    }
    write_seed("fuzz_skel_rtp", lose ? "studio-packets-lost.bin" : "studio-packets.bin", seed);
    if (!lose) {
      // The stream again through a reassembler whose largest unit is 2 kB (the first control
      // byte's bits 3-5): the key frame is dropped as too large.
      seed[0] |= 3 << 3;
      write_seed("fuzz_skel_rtp", "studio-packets-2k-units.bin", seed);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_seeds CORPUS_DIR CAPTURE_DIR\n");
    return 2;
  }
  gst_init(nullptr, nullptr);
  corpus = argv[1];
  const fs::path capture = argv[2];
  try {
    documents();
    calibration();
    ply(capture / "ply");
    rgbd(capture / "rgbd");
    skel(capture / "skel");
    rtp(capture / "rtp.bin");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
