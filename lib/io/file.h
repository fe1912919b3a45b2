// Reading a whole file into memory, with the errors the project's loaders report.
//
// Thread-safety: a free function without shared state.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace ti::io {

// The bytes of `path`. Throws core::Error "<path>: not a regular file", "<path>: cannot open the
// <what>" or "<path>: cannot read the <what>", `what` naming the kind of file ("rig file").
std::string read_file(const std::filesystem::path& path, std::string_view what);

}  // namespace ti::io
