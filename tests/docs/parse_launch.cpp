// Parses gst-launch-1.0 pipeline descriptions as gst-launch-1.0 does (gst_parse_launchv), without
// playing them: every element is made and its properties set, and the links are made, but the
// pipeline stays in NULL, so nothing is opened. With GST_PARSE_FLAG_FATAL_ERRORS an unknown
// property or a link that cannot be made is an error, not a warning.
//
// Input (stdin), one description a line: a label, then the argv words, separated by 0x1f.
// Output (stdout), one line each: label TAB status [TAB element] TAB message, where status is
// ok, no-element (with the missing element's name) or error. Exits with 1 when any failed.
// Usage: parse_launch < descriptions   (tests/docs/launch_lines.py writes them)

#include <gst/gst.h>

#include <iostream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  for (;;) {
    const auto end = line.find(separator, start);
    out.push_back(line.substr(start, end - start));
    if (end == std::string::npos)
      return out;
    start = end + 1;
  }
}

// The element name a GST_PARSE_ERROR_NO_SUCH_ELEMENT message quotes ("no element \"x264enc\"").
std::string quoted_name(const std::string& message) {
  const auto first = message.find('"');
  const auto last = message.find('"', first + 1);
  if (first == std::string::npos || last == std::string::npos)
    return "";
  return message.substr(first + 1, last - first - 1);
}

}  // namespace

int main(int argc, char** argv) {
  gst_init(&argc, &argv);
  int failed = 0;
  std::string line;
  while (std::getline(std::cin, line)) {
    if (line.empty())
      continue;
    std::vector<std::string> words = split(line, '\x1f');
    const std::string label = words.front();
    std::vector<gchar*> args;
    for (std::size_t i = 1; i < words.size(); ++i)
      args.push_back(words[i].data());
    args.push_back(nullptr);

    GError* error = nullptr;
    GstElement* pipeline = gst_parse_launchv_full(const_cast<const gchar**>(args.data()), nullptr,
                                                  GST_PARSE_FLAG_FATAL_ERRORS, &error);
    if (error == nullptr && pipeline != nullptr) {
      std::cout << label << "\tok\n";
    } else {
      ++failed;
      const std::string message = error != nullptr ? error->message : "no pipeline";
      if (error != nullptr &&
          g_error_matches(error, GST_PARSE_ERROR, GST_PARSE_ERROR_NO_SUCH_ELEMENT)) {
        std::cout << label << "\tno-element\t" << quoted_name(message) << '\t' << message << '\n';
      } else {
        std::cout << label << "\terror\t" << message << '\n';
      }
    }
    g_clear_error(&error);
    if (pipeline != nullptr)
      gst_object_unref(pipeline);
  }
  return failed > 0 ? 1 : 0;
}
