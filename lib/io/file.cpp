#include "file.h"

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace ti::io {

std::string read_file(const std::filesystem::path& path, std::string_view what) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw core::Error(path.string() + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw core::Error(path.string() + ": cannot open the " + std::string(what));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad())
    throw core::Error(path.string() + ": cannot read the " + std::string(what));
  return text.str();
}

}  // namespace ti::io
