#include "calibration_string.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <vector>

#include "core/error.h"

namespace ti::gst {

namespace {

void append_numbers(std::string& out, const double* v, int n) {
  char buf[32];
  for (int i = 0; i < n; ++i) {
    if (i)
      out += ',';
    auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v[i]);
    out.append(buf, p);
  }
}

std::vector<double> parse_numbers(std::string_view key, std::string_view text, std::size_t count) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view tok = text.substr(pos, comma - pos);
    double d = 0;
    auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), d);
    if (tok.empty() || ec != std::errc() || p != tok.data() + tok.size() || !std::isfinite(d))
      throw core::Error("calibration field '" + std::string(key) + "': '" + std::string(tok) +
                        "' is not a finite number");
    v.push_back(d);
    pos = comma + 1;
  }
  if (v.size() != count)
    throw core::Error("calibration field '" + std::string(key) + "': expected " +
                      std::to_string(count) + " numbers, found " + std::to_string(v.size()));
  return v;
}

int parse_int(std::string_view key, std::string_view tok) {
  int v = 0;
  auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (tok.empty() || ec != std::errc() || p != tok.data() + tok.size() || v <= 0 || v > 65535)
    throw core::Error("calibration field '" + std::string(key) + "': bad image size '" +
                      std::string(tok) + "'");
  return v;
}

}  // namespace

std::string format_calibration(const core::Camera& c) {
  const bool finite =
      std::isfinite(c.intrinsics.fx) && std::isfinite(c.intrinsics.fy) &&
      std::isfinite(c.intrinsics.cx) && std::isfinite(c.intrinsics.cy) &&
      std::ranges::all_of(c.distortion.coefficients(), [](double v) { return std::isfinite(v); }) &&
      c.extrinsics.rotation.allFinite() && c.extrinsics.translation_m.allFinite();
  if (!finite)
    throw core::Error("calibration: the camera has a non-finite parameter");
  std::string s = std::string("model=") + kCameraModelName + ";size=" + std::to_string(c.width) +
                  "x" + std::to_string(c.height) + ";K=";
  const std::array<double, 4> k = {c.intrinsics.fx, c.intrinsics.fy, c.intrinsics.cx,
                                   c.intrinsics.cy};
  append_numbers(s, k.data(), 4);
  s += ";D=";
  const auto d = c.distortion.coefficients();
  append_numbers(s, d.data(), 5);
  s += ";R=";
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = c.extrinsics.rotation;
  append_numbers(s, r.data(), 9);
  s += ";t=";
  append_numbers(s, c.extrinsics.translation_m.data(), 3);
  return s;
}

core::Camera parse_calibration(std::string_view text) {
  std::map<std::string, std::string, std::less<>> fields;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t semi = std::min(text.find(';', pos), text.size());
    const std::string_view item = text.substr(pos, semi - pos);
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos)
      throw core::Error("calibration: '" + std::string(item) + "' is not key=value");
    if (!fields.emplace(std::string(item.substr(0, eq)), std::string(item.substr(eq + 1))).second)
      throw core::Error("calibration: duplicate field '" + std::string(item.substr(0, eq)) + "'");
    pos = semi + 1;
  }
  for (const auto& [key, value] : fields)
    if (key != "model" && key != "size" && key != "K" && key != "D" && key != "R" && key != "t")
      throw core::Error("calibration: unknown field '" + key + "'");
  auto need = [&](const char* key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end())
      throw core::Error(std::string("calibration: missing field '") + key + "'");
    return it->second;
  };
  if (need("model") != kCameraModelName)
    throw core::Error("calibration field 'model': unknown camera model '" + need("model") +
                      "' (expected " + kCameraModelName + ")");
  core::Camera c;
  const std::string& size = need("size");
  const std::size_t x = size.find('x');
  if (x == std::string::npos)
    throw core::Error("calibration field 'size': expected WIDTHxHEIGHT");
  c.width = parse_int("size", std::string_view(size).substr(0, x));
  c.height = parse_int("size", std::string_view(size).substr(x + 1));
  const auto k = parse_numbers("K", need("K"), 4);
  c.intrinsics = {k[0], k[1], k[2], k[3]};
  if (!(k[0] > 0 && k[1] > 0))
    throw core::Error("calibration field 'K': focal lengths must be positive");
  const auto d = parse_numbers("D", need("D"), 5);
  c.distortion = {d[0], d[1], d[2], d[3], d[4]};
  const auto r = parse_numbers("R", need("R"), 9);
  c.extrinsics.rotation = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>(r.data());
  if (!core::is_rotation(c.extrinsics.rotation))
    throw core::Error("calibration field 'R': not a rotation matrix");
  const auto t = parse_numbers("t", need("t"), 3);
  c.extrinsics.translation_m = {t[0], t[1], t[2]};
  return c;
}

}  // namespace ti::gst
