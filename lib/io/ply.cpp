#include "ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>

namespace ti::io {

namespace {

static_assert(std::endian::native == std::endian::little,
              "this PLY code assumes a little-endian host");

// Longest header we accept; real headers are a few hundred bytes.
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
    case Scalar::kUint8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUint16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUint32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 0;
}

bool is_integer(Scalar s) {
  return s != Scalar::kFloat32 && s != Scalar::kFloat64;
}

std::optional<Scalar> scalar_from_name(std::string_view n) {
  if (n == "char" || n == "int8")
    return Scalar::kInt8;
  if (n == "uchar" || n == "uint8")
    return Scalar::kUint8;
  if (n == "short" || n == "int16")
    return Scalar::kInt16;
  if (n == "ushort" || n == "uint16")
    return Scalar::kUint16;
  if (n == "int" || n == "int32")
    return Scalar::kInt32;
  if (n == "uint" || n == "uint32")
    return Scalar::kUint32;
  if (n == "float" || n == "float32")
    return Scalar::kFloat32;
  if (n == "double" || n == "float64")
    return Scalar::kFloat64;
  return std::nullopt;
}

// Range of an integer type, as doubles (exact for every type here).
std::pair<double, double> integer_range(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
      return {-128, 127};
    case Scalar::kUint8:
      return {0, 255};
    case Scalar::kInt16:
      return {-32768, 32767};
    case Scalar::kUint16:
      return {0, 65535};
    case Scalar::kInt32:
      return {-2147483648.0, 2147483647.0};
    case Scalar::kUint32:
      return {0, 4294967295.0};
    default:
      return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  }
}

struct Property {
  std::string name;
  Scalar type = Scalar::kFloat32;  // item type for lists
  bool is_list = false;
  Scalar count_type = Scalar::kUint8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
};

struct Header {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<Element> elements;
  std::size_t size = 0;  // bytes up to and including the end_header line
};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
      ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t')
      ++j;
    if (j > i)
      out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::optional<std::uint64_t> parse_count(std::string_view s) {
  std::uint64_t v = 0;
  if (s.empty())
    return std::nullopt;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size())
    return std::nullopt;
  return v;
}

PlyReadResult make_error(std::string msg) {
  PlyReadResult r;
  r.status = PlyStatus::kError;
  r.error = std::move(msg);
  return r;
}

PlyReadResult need_more(std::size_t min_bytes = 0) {
  PlyReadResult r;
  r.status = PlyStatus::kNeedMore;
  r.min_bytes = min_bytes;
  return r;
}

// Parses the header. Returns nullopt in `header` with `result` set when it cannot (yet).
// Long as one piece: one pass over the header's lines, in the order PLY gives them.
std::optional<Header> parse_header(std::string_view text, bool end_of_data, PlyReadResult& result) {
  constexpr std::string_view kMagic = "ply";
  if (text.size() < 4) {
    const std::size_t n = std::min(text.size(), kMagic.size());
    if (text.substr(0, n) != kMagic.substr(0, n)) {
      result = make_error("not a PLY file (it does not start with 'ply')");
    } else {
      result =
          end_of_data ? make_error("truncated: the file ends inside the PLY header") : need_more();
    }
    return std::nullopt;
  }
  if (text.substr(0, 3) != kMagic || (text[3] != '\n' && text[3] != '\r')) {
    result = make_error("not a PLY file (it does not start with 'ply')");
    return std::nullopt;
  }
  if (text[3] == '\r' && text.size() > 4 && text[4] != '\n') {
    result = make_error("the PLY header uses CR-only line ends; PLY needs LF or CR LF");
    return std::nullopt;
  }
  Header h;
  bool have_format = false;
  std::size_t pos = 0;
  int line_no = 0;
  while (true) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) {
      if (text.size() > kMaxHeaderBytes) {
        result = make_error("no 'end_header' in the first " + std::to_string(kMaxHeaderBytes) +
                            " bytes");
      } else if (end_of_data) {
        result = make_error("truncated: the file ends inside the PLY header");
      } else {
        result = need_more();
      }
      return std::nullopt;
    }
    if (nl > kMaxHeaderBytes) {
      result =
          make_error("no 'end_header' in the first " + std::to_string(kMaxHeaderBytes) + " bytes");
      return std::nullopt;
    }
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r')
      line.remove_suffix(1);
    const auto tok = split(line);
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    if (line_no == 1)
      continue;  // "ply"
    if (tok.empty())
      continue;
    const std::string_view kw = tok[0];
    if (kw == "comment" || kw == "obj_info")
      continue;
    if (kw == "format") {
      if (have_format) {
        result = make_error(where + "a second 'format' line");
        return std::nullopt;
      }
      if (tok.size() != 3) {
        result = make_error(where +
                            "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
        return std::nullopt;
      }
      if (tok[1] == "ascii")
        h.format = PlyFormat::kAscii;
      else if (tok[1] == "binary_little_endian")
        h.format = PlyFormat::kBinaryLittleEndian;
      else if (tok[1] == "binary_big_endian")
        h.format = PlyFormat::kBinaryBigEndian;
      else {
        result = make_error(where + "unknown format '" + std::string(tok[1]) + "'");
        return std::nullopt;
      }
      if (tok[2] != "1.0" && tok[2] != "1") {
        result = make_error(where + "unsupported PLY version '" + std::string(tok[2]) + "'");
        return std::nullopt;
      }
      have_format = true;
    } else if (kw == "element") {
      const auto count = tok.size() == 3 ? parse_count(tok[2]) : std::nullopt;
      if (!count) {
        result = make_error(where + "expected 'element <name> <count>'");
        return std::nullopt;
      }
      h.elements.push_back({std::string(tok[1]), *count, {}});
    } else if (kw == "property") {
      if (h.elements.empty()) {
        result = make_error(where + "property before any element");
        return std::nullopt;
      }
      Property p;
      if (tok.size() == 5 && tok[1] == "list") {
        const auto ct = scalar_from_name(tok[2]);
        const auto it = scalar_from_name(tok[3]);
        if (!ct || !it || !is_integer(*ct)) {
          result = make_error(where + "bad list property types '" + std::string(tok[2]) + " " +
                              std::string(tok[3]) + "'");
          return std::nullopt;
        }
        p = {std::string(tok[4]), *it, true, *ct};
      } else if (tok.size() == 3) {
        const auto t = scalar_from_name(tok[1]);
        if (!t) {
          result = make_error(where + "unknown property type '" + std::string(tok[1]) + "'");
          return std::nullopt;
        }
        p = {std::string(tok[2]), *t, false, Scalar::kUint8};
      } else {
        result = make_error(
            where +
            "expected 'property <type> <name>' or 'property list <count type> <item type> <name>'");
        return std::nullopt;
      }
      h.elements.back().props.push_back(std::move(p));
    } else if (kw == "end_header") {
      if (tok.size() != 1) {
        result = make_error(where + "unexpected text after 'end_header'");
        return std::nullopt;
      }
      h.size = pos;
      break;
    } else {
      result = make_error(where + "unknown header keyword '" + std::string(kw) + "'");
      return std::nullopt;
    }
  }
  if (!have_format) {
    result = make_error("the PLY header has no 'format' line");
    return std::nullopt;
  }
  for (const Element& e : h.elements) {
    if (e.count > 0 && e.props.empty()) {
      result = make_error("element '" + e.name + "' declares " + std::to_string(e.count) +
                          " items but no property");
      return std::nullopt;
    }
  }
  return h;
}

// Smallest number of bytes one item of `e` can take in the body.
std::size_t min_item_bytes(const Element& e, PlyFormat format) {
  std::size_t n = 0;
  for (const Property& p : e.props) {
    if (format == PlyFormat::kAscii)
      n += 2;  // at least one character and one separator
    else
      n += p.is_list ? scalar_size(p.count_type) : scalar_size(p.type);
  }
  return n;
}

// Lower bound of the whole file's size, saturating.
std::size_t min_file_bytes(const Header& h) {
  std::size_t total = h.size;
  for (const Element& e : h.elements) {
    const std::size_t item = min_item_bytes(e, h.format);
    if (item != 0 && e.count > (std::numeric_limits<std::size_t>::max() - total) / item)
      return std::numeric_limits<std::size_t>::max();
    total += static_cast<std::size_t>(e.count) * item;
  }
  // The last ASCII value needs no separator after it.
  if (h.format == PlyFormat::kAscii && total > h.size)
    --total;
  return total;
}

// Where the cloud's fields come from in the vertex element.
struct VertexMapping {
  int x = -1, y = -1, z = -1;
  int r = -1, g = -1, b = -1;
  int packed = -1;  // PCL's packed rgb / rgba
  int cluster = -1;
};

int find_scalar(const Element& e, std::initializer_list<std::string_view> names) {
  for (std::string_view n : names)
    for (std::size_t i = 0; i < e.props.size(); ++i)
      if (!e.props[i].is_list && e.props[i].name == n)
        return static_cast<int>(i);
  return -1;
}

std::uint8_t colour_byte(double v, Scalar type) {
  switch (type) {
    case Scalar::kUint8:
      return static_cast<std::uint8_t>(v);
    case Scalar::kUint16:
      return static_cast<std::uint8_t>(static_cast<std::uint32_t>(v) >> 8);
    case Scalar::kFloat32:
    case Scalar::kFloat64: {
      if (std::isnan(v))
        return 0;
      return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
    }
    default:
      return static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
  }
}

core::Rgb8 unpack_rgb(double v, Scalar type) {
  std::uint32_t bits;
  if (type == Scalar::kFloat32) {
    bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
  } else if (type == Scalar::kFloat64) {
    bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
  } else {
    bits = static_cast<std::uint32_t>(static_cast<std::int64_t>(v));
  }
  return {static_cast<std::uint8_t>(bits >> 16), static_cast<std::uint8_t>(bits >> 8),
          static_cast<std::uint8_t>(bits)};
}

// Reads the body item by item, from binary bytes or ASCII tokens.
class BodyReader {
 public:
  BodyReader(std::span<const std::uint8_t> data, std::size_t pos, PlyFormat format,
             bool end_of_data)
      : data_(data), pos_(pos), format_(format), end_of_data_(end_of_data) {}

  enum class Got { kValue, kShort, kBad };

  // Reads one value of type `t` into `out`.
  Got read(Scalar t, double& out) {
    return format_ == PlyFormat::kAscii ? read_ascii(t, out) : read_binary(t, out);
  }

  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  const std::string& bad_token() const { return bad_; }

  // After the last element: ASCII files end their last line with a newline; take it too.
  void finish() {
    if (format_ != PlyFormat::kAscii)
      return;
    while (pos_ < data_.size() &&
           (data_[pos_] == ' ' || data_[pos_] == '\t' || data_[pos_] == '\r'))
      ++pos_;
    if (pos_ < data_.size() && data_[pos_] == '\n')
      ++pos_;
  }

 private:
  Got read_binary(Scalar t, double& out) {
    const std::size_t n = scalar_size(t);
    if (remaining() < n)
      return Got::kShort;
    std::uint8_t b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (format_ == PlyFormat::kBinaryBigEndian)
      std::reverse(b, b + n);
    switch (t) {
      case Scalar::kInt8:
        out = static_cast<std::int8_t>(b[0]);
        break;
      case Scalar::kUint8:
        out = b[0];
        break;
      case Scalar::kInt16: {
        std::int16_t v;
        std::memcpy(&v, b, 2);
        out = v;
        break;
      }
      case Scalar::kUint16: {
        std::uint16_t v;
        std::memcpy(&v, b, 2);
        out = v;
        break;
      }
      case Scalar::kInt32: {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        out = v;
        break;
      }
      case Scalar::kUint32: {
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        out = v;
        break;
      }
      case Scalar::kFloat32: {
        float v;
        std::memcpy(&v, b, 4);
        out = v;
        break;
      }
      case Scalar::kFloat64: {
        double v;
        std::memcpy(&v, b, 8);
        out = v;
        break;
      }
    }
    return Got::kValue;
  }

  static bool is_space(std::uint8_t c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

  Got read_ascii(Scalar t, double& out) {
    while (pos_ < data_.size() && is_space(data_[pos_]))
      ++pos_;
    std::size_t end = pos_;
    while (end < data_.size() && !is_space(data_[end]))
      ++end;
    if (end == pos_)
      return Got::kShort;
    // A token that touches the end of a partial stream may continue in the next chunk.
    if (end == data_.size() && !end_of_data_)
      return Got::kShort;
    const char* first = reinterpret_cast<const char*>(data_.data() + pos_);
    const char* last = reinterpret_cast<const char*>(data_.data() + end);
    const char* p = first;
    if (p + 1 < last && *p == '+' && p[1] != '-')
      ++p;
    auto [q, ec] = std::from_chars(p, last, out);
    if (ec != std::errc() || q != last) {
      // A value cut off by the end of the data reads as a truncation, not as a bad value.
      if (end == data_.size())
        return Got::kShort;
      bad_.assign(first, std::min<std::size_t>(last - first, 40));
      return Got::kBad;
    }
    if (is_integer(t)) {
      const auto [lo, hi] = integer_range(t);
      if (out != std::floor(out) || out < lo || out > hi) {
        bad_.assign(first, std::min<std::size_t>(last - first, 40));
        return Got::kBad;
      }
    }
    pos_ = end;
    return Got::kValue;
  }

  std::span<const std::uint8_t> data_;
  std::size_t pos_;
  PlyFormat format_;
  bool end_of_data_;
  std::string bad_;
};

std::string format_name(PlyFormat f) {
  switch (f) {
    case PlyFormat::kAscii:
      return "ascii";
    case PlyFormat::kBinaryLittleEndian:
      return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian:
      return "binary_big_endian";
  }
  return "?";
}

}  // namespace

// Long as one piece: the checks in the order the bytes come, each bounding the next.
PlyReadResult read_ply(std::span<const std::uint8_t> data, bool end_of_data) {
  PlyReadResult result;
  const std::string_view text(reinterpret_cast<const char*>(data.data()),
                              std::min(data.size(), kMaxHeaderBytes + 1));
  const std::optional<Header> header = parse_header(text, end_of_data, result);
  if (!header)
    return result;
  const Header& h = *header;

  const Element* vertex = nullptr;
  for (const Element& e : h.elements)
    if (e.name == "vertex") {
      vertex = &e;
      break;
    }
  if (!vertex)
    return make_error("the PLY file has no 'vertex' element");
  VertexMapping m;
  m.x = find_scalar(*vertex, {"x"});
  m.y = find_scalar(*vertex, {"y"});
  m.z = find_scalar(*vertex, {"z"});
  if (m.x < 0 || m.y < 0 || m.z < 0)
    return make_error("the 'vertex' element lacks a scalar '" +
                      std::string(m.x < 0   ? "x"
                                  : m.y < 0 ? "y"
                                            : "z") +
                      "' property");
  for (auto names :
       {std::array<std::string_view, 3>{"red", "green", "blue"},
        std::array<std::string_view, 3>{"r", "g", "b"},
        std::array<std::string_view, 3>{"diffuse_red", "diffuse_green", "diffuse_blue"}}) {
    const int r = find_scalar(*vertex, {names[0]}), g = find_scalar(*vertex, {names[1]}),
              b = find_scalar(*vertex, {names[2]});
    if (r >= 0 && g >= 0 && b >= 0) {
      m.r = r, m.g = g, m.b = b;
      break;
    }
  }
  if (m.r < 0)
    m.packed = find_scalar(*vertex, {"rgb", "rgba"});
  m.cluster = find_scalar(*vertex, {"cluster"});
  if (m.cluster >= 0 && !is_integer(vertex->props[m.cluster].type))
    return make_error("the 'cluster' property must have an integer type");

  // Refuse (or wait for) a body that cannot hold the declared counts before touching it, so a
  // lying header never causes a large allocation or a long loop.
  const std::size_t min_bytes = min_file_bytes(h);
  std::string declared;
  for (const Element& e : h.elements)
    declared += (declared.empty() ? "'" : ", '") + ("element " + e.name + " ") +
                std::to_string(e.count) + "'";
  if (min_bytes == std::numeric_limits<std::size_t>::max())
    return make_error("the header declares " + declared + ", more data than any file can hold");
  if (data.size() < min_bytes) {
    if (!end_of_data)
      return need_more(min_bytes);
    return make_error("truncated: the header declares " + declared + " (at least " +
                      std::to_string(min_bytes - h.size) + " bytes of " + format_name(h.format) +
                      " data) but only " + std::to_string(data.size() - h.size) +
                      " bytes follow the header");
  }

  BodyReader rd(data, h.size, h.format, end_of_data);
  core::PointCloud cloud;
  cloud.set_has_cluster(m.cluster >= 0);
  std::vector<double> values;
  for (const Element& e : h.elements) {
    const bool is_vertex = &e == vertex;
    if (is_vertex) {
      // Bounded by the data present: min_file_bytes() checked count * item size above.
      cloud.reserve(static_cast<std::size_t>(e.count));
    }
    values.assign(e.props.size(), 0.0);
    for (std::uint64_t item = 0; item < e.count; ++item) {
      for (std::size_t pi = 0; pi < e.props.size(); ++pi) {
        const Property& p = e.props[pi];
        auto fail = [&](BodyReader::Got got, const char* what) -> PlyReadResult {
          if (got == BodyReader::Got::kShort) {
            if (!end_of_data)
              return need_more(min_bytes);
            return make_error("truncated: the data ends in element '" + e.name + "' item " +
                              std::to_string(item) + " of " + std::to_string(e.count));
          }
          return make_error("element '" + e.name + "' item " + std::to_string(item) +
                            ", property '" + p.name + "': " + what + " '" + rd.bad_token() + "'");
        };
        double v = 0;
        if (p.is_list) {
          auto got = rd.read(p.count_type, v);
          if (got != BodyReader::Got::kValue)
            return fail(got, "bad list count");
          if (v < 0)
            return make_error("element '" + e.name + "' item " + std::to_string(item) +
                              ", property '" + p.name + "': negative list count " +
                              std::to_string(static_cast<long long>(v)));
          const std::size_t n = static_cast<std::size_t>(v);
          const std::size_t item_min = h.format == PlyFormat::kAscii ? 2 : scalar_size(p.type);
          if (n > rd.remaining() / item_min + 1) {
            if (!end_of_data)
              return need_more(min_bytes);
            return make_error("truncated: element '" + e.name + "' item " + std::to_string(item) +
                              " declares a list of " + std::to_string(n) +
                              " values, more than the data holds");
          }
          for (std::size_t k = 0; k < n; ++k) {
            got = rd.read(p.type, v);
            if (got != BodyReader::Got::kValue)
              return fail(got, "bad list value");
          }
          continue;
        }
        const auto got = rd.read(p.type, v);
        if (got != BodyReader::Got::kValue)
          return fail(got, "bad value");
        values[pi] = v;
      }
      if (!is_vertex)
        continue;
      const Eigen::Vector3f pos(static_cast<float>(values[m.x]), static_cast<float>(values[m.y]),
                                static_cast<float>(values[m.z]));
      core::Rgb8 c{255, 255, 255};
      if (m.r >= 0) {
        c = {colour_byte(values[m.r], vertex->props[m.r].type),
             colour_byte(values[m.g], vertex->props[m.g].type),
             colour_byte(values[m.b], vertex->props[m.b].type)};
      } else if (m.packed >= 0) {
        c = unpack_rgb(values[m.packed], vertex->props[m.packed].type);
      }
      std::uint8_t cluster = 0;
      if (m.cluster >= 0) {
        const double cv = values[m.cluster];
        if (cv < 0 || cv > 255)
          return make_error("element 'vertex' item " + std::to_string(item) + ": cluster index " +
                            std::to_string(static_cast<long long>(cv)) +
                            " is out of range [0, 255]");
        cluster = static_cast<std::uint8_t>(cv);
      }
      cloud.push_back(pos, c, cluster);
    }
  }
  rd.finish();
  result.status = PlyStatus::kComplete;
  result.cloud = std::move(cloud);
  result.consumed = rd.pos();
  result.format = h.format;
  return result;
}

namespace {

template <typename T>
void put(std::vector<std::uint8_t>& out, T v, bool big_endian) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian)
    std::reverse(b, b + sizeof(T));
  out.insert(out.end(), b, b + sizeof(T));
}

void put_text(std::vector<std::uint8_t>& out, std::string_view s) {
  out.insert(out.end(), s.begin(), s.end());
}

}  // namespace

std::vector<std::uint8_t> write_ply(const core::PointCloud& cloud, const PlyWriteOptions& options) {
  const bool with_cluster = options.write_cluster && cloud.has_cluster();
  std::string header = "ply\nformat " + format_name(options.format) + " 1.0\n";
  if (!options.comment.empty()) {
    std::string c = options.comment;
    std::replace(c.begin(), c.end(), '\n', ' ');
    std::replace(c.begin(), c.end(), '\r', ' ');
    header += "comment " + c + "\n";
  }
  header += "element vertex " + std::to_string(cloud.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (with_cluster)
    header += "property uchar cluster\n";
  header += "end_header\n";

  std::vector<std::uint8_t> out;
  const std::size_t n = cloud.size();
  const auto xyz = cloud.xyz();
  const auto rgb = cloud.rgb();
  const auto cl = cloud.clusters();
  if (options.format == PlyFormat::kAscii) {
    out.reserve(header.size() + n * 48);
    put_text(out, header);
    char buf[64];
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        auto [p, ec] = std::to_chars(buf, buf + sizeof buf, xyz[3 * i + k]);
        *p++ = ' ';
        out.insert(out.end(), buf, p);
      }
      for (int k = 0; k < 3; ++k) {
        auto [p, ec] = std::to_chars(buf, buf + sizeof buf, static_cast<int>(rgb[3 * i + k]));
        *p++ = (k < 2 || with_cluster) ? ' ' : '\n';
        out.insert(out.end(), buf, p);
      }
      if (with_cluster) {
        auto [p, ec] = std::to_chars(buf, buf + sizeof buf, static_cast<int>(cl[i]));
        *p++ = '\n';
        out.insert(out.end(), buf, p);
      }
    }
    return out;
  }
  const bool big = options.format == PlyFormat::kBinaryBigEndian;
  out.reserve(header.size() + n * (with_cluster ? 16 : 15));
  put_text(out, header);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      put(out, xyz[3 * i + k], big);
    out.insert(out.end(), rgb.begin() + 3 * i, rgb.begin() + 3 * i + 3);
    if (with_cluster)
      out.push_back(cl[i]);
  }
  return out;
}

}  // namespace ti::io
