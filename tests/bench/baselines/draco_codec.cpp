// Google Draco as a baseline (cloud_codec.h).
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <stdexcept>

#include "cloud_codec.h"

namespace ti::bench {
namespace {

class DracoCodec : public CloudCodec {
 public:
  DracoCodec(int bits, int speed) : bits_(bits), speed_(speed) {}
  std::string name() const override { return "Draco"; }
  std::string setting() const override {
    return "position " + std::to_string(bits_) + " bits, speed " + std::to_string(speed_);
  }

  std::vector<std::uint8_t> encode(const BenchFrame& frame) override {
    const core::PointCloud& c = frame.cloud;
    draco::PointCloudBuilder b;
    b.Start(std::uint32_t(c.size()));
    const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int col = b.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8);
    if (!c.empty()) {
      b.SetAttributeValuesForAllPoints(pos, c.xyz().data(), 3 * sizeof(float));
      b.SetAttributeValuesForAllPoints(col, c.rgb().data(), 3);
    }
    std::unique_ptr<draco::PointCloud> pc = b.Finalize(false);
    draco::Encoder enc;
    enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits_);
    enc.SetSpeedOptions(speed_, speed_);
    draco::EncoderBuffer buf;
    const draco::Status st = enc.EncodePointCloudToBuffer(*pc, &buf);
    if (!st.ok())
      throw std::runtime_error("Draco cannot encode: " + st.error_msg_string());
    return {buf.data(), buf.data() + buf.size()};
  }

  core::PointCloud decode(std::span<const std::uint8_t> bytes) override {
    draco::DecoderBuffer db;
    db.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    draco::Decoder dec;
    auto so = dec.DecodePointCloudFromBuffer(&db);
    if (!so.ok())
      throw std::runtime_error("Draco cannot decode: " + so.status().error_msg_string());
    const std::unique_ptr<draco::PointCloud> pc = std::move(so).value();
    const draco::PointAttribute* pos = pc->GetNamedAttribute(draco::GeometryAttribute::POSITION);
    const draco::PointAttribute* col = pc->GetNamedAttribute(draco::GeometryAttribute::COLOR);
    core::PointCloud out;
    out.reserve(pc->num_points());
    for (draco::PointIndex i(0); i < pc->num_points(); ++i) {
      float p[3] = {0, 0, 0};
      std::uint8_t c[3] = {0, 0, 0};
      pos->ConvertValue<float, 3>(pos->mapped_index(i), p);
      if (col)
        col->ConvertValue<std::uint8_t, 3>(col->mapped_index(i), c);
      out.push_back({p[0], p[1], p[2]}, {c[0], c[1], c[2]});
    }
    return out;
  }

 private:
  int bits_, speed_;
};

}  // namespace

std::unique_ptr<CloudCodec> make_draco(int position_bits, int speed) {
  return std::make_unique<DracoCodec>(position_bits, speed);
}

}  // namespace ti::bench
