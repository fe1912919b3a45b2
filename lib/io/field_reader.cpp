#include "field_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>

#include "core/error.h"

namespace ti::io {

namespace {

// The shortest text that reads back as `v`: "1.5", "4294967297", "1e+20".
std::string real_text(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

}  // namespace

std::string type_name(const cv::FileNode& n) {
  if (n.isInt())
    return "an integer";
  if (n.isReal())
    return "a number";
  if (n.isString())
    return "a string";
  if (n.isSeq())
    return "a sequence";
  if (n.isMap())
    return "a map";
  return "empty";
}

void FieldReader::fail(const std::string& path, const std::string& what) const {
  throw core::Error(file_ + ": " + path + ": " + what);
}

cv::FileNode FieldReader::require(const cv::FileNode& parent, const char* key,
                                  const std::string& path) const {
  cv::FileNode n = parent[key];
  if (n.empty() || n.isNone())
    fail(path, "missing");
  return n;
}

int FieldReader::integer(const cv::FileNode& parent, const char* key, const std::string& path,
                         int min, int max) const {
  cv::FileNode n = require(parent, key, path);
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (n.isReal()) {
    // Integers beyond 32 bits arrive as reals (prepare_document), where OpenCV would have wrapped
    // them (4294967297 read as 1).
    const double v = n.real();
    if (v != std::floor(v) || (v >= min && v <= max))
      fail(path, "expected an integer, found a number (" + real_text(v) + ")");
    fail(path, real_text(v) + " is out of range " + range);
  }
  if (!n.isInt())
    fail(path, "expected an integer, found " + type_name(n));
  const int v = static_cast<int>(n);
  if (v < min || v > max)
    fail(path, std::to_string(v) + " is out of range " + range);
  return v;
}

double FieldReader::number(const cv::FileNode& n, const std::string& path) const {
  if (!n.isInt() && !n.isReal())
    fail(path, "expected a number, found " + type_name(n));
  const double v = static_cast<double>(n);
  if (!std::isfinite(v))
    fail(path, "not a finite number");
  return v;
}

double FieldReader::number(const cv::FileNode& parent, const char* key,
                           const std::string& path) const {
  return number(require(parent, key, path), path);
}

std::vector<double> FieldReader::numbers(const cv::FileNode& parent, const char* key,
                                         const std::string& path, std::size_t count,
                                         const char* what) const {
  cv::FileNode n = require(parent, key, path);
  if (!n.isSeq())
    fail(path, "expected a sequence of " + std::string(what) + ", found " + type_name(n));
  if (n.size() != count)
    fail(path, "expected " + std::to_string(count) + " numbers (" + what + "), found " +
                   std::to_string(n.size()));
  std::vector<double> v(count);
  for (std::size_t i = 0; i < count; ++i)
    v[i] = number(n[static_cast<int>(i)], path + "[" + std::to_string(i) + "]");
  return v;
}

std::string FieldReader::string(const cv::FileNode& parent, const char* key,
                                const std::string& path) const {
  cv::FileNode n = require(parent, key, path);
  if (!n.isString())
    fail(path, "expected a string, found " + type_name(n));
  return static_cast<std::string>(n);
}

void check_keys(const FieldReader& rd, const cv::FileNode& map, const std::string& path,
                std::initializer_list<std::string_view> allowed) {
  std::set<std::string> seen;
  for (const std::string& key : map.keys()) {
    const std::string where = path.empty() ? key : path + "." + key;
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      rd.fail(where, "unknown field");
    if (!seen.insert(key).second)
      rd.fail(where, "given twice");
  }
}

}  // namespace ti::io
