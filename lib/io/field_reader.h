// Reading typed fields of a cv::FileStorage document (the YAML rig file, the JSON skeleton and
// pose files) with errors that name the file and the field: "<file>: <path>: <problem>", e.g.
// "studio.yaml: clusters[2].cameras[1].fx: expected a number, found a string".
// Thread-safety: value types; no shared state.
#pragma once

#include <initializer_list>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace ti::io {

// "an integer", "a number", "a string", "a sequence", "a map" or "empty".
std::string type_name(const cv::FileNode& n);

// Reads typed fields and throws core::Error("<file>: <path>: <problem>").
class FieldReader {
 public:
  explicit FieldReader(std::string_view file) : file_(file) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const;
  cv::FileNode require(const cv::FileNode& parent, const char* key, const std::string& path) const;
  // An integer in [min, max]. A real is refused, and so is an integer beyond 32 bits, which
  // reaches it as a real when the text went through prepare_document (document.h):
  // "4294967297 is out of range [0, 1048576]", "expected an integer, found a number (1.5)".
  int integer(const cv::FileNode& parent, const char* key, const std::string& path, int min,
              int max) const;
  double number(const cv::FileNode& n, const std::string& path) const;
  double number(const cv::FileNode& parent, const char* key, const std::string& path) const;
  // Exactly `count` numbers; `what` describes them in the error ("k1, k2, p1, p2, k3").
  std::vector<double> numbers(const cv::FileNode& parent, const char* key, const std::string& path,
                              std::size_t count, const char* what) const;
  std::string string(const cv::FileNode& parent, const char* key, const std::string& path) const;
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

// Refuses keys that the format does not define (a misspelt key would otherwise vanish) and keys
// given twice (OpenCV keeps both and reads the first).
void check_keys(const FieldReader& rd, const cv::FileNode& map, const std::string& path,
                std::initializer_list<std::string_view> allowed);

}  // namespace ti::io
