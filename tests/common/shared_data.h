// Where tests find the real data that is not part of the repository: ../shared/data next to the
// project root (docs/architecture.md). Tests that need it skip when it is missing, or fail with
// the path when run under CI (CI=true), so a CI machine without the data cannot pass silently.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace ti::test {

// The project root: $TI_SOURCE_ROOT (set by `meson test`), else found from this file's path
// (__FILE__ may be relative to the build directory, the parent of the executable's directory).
inline std::filesystem::path source_root() {
  if (const char* env = std::getenv("TI_SOURCE_ROOT"); env && *env)
    return env;
  const std::filesystem::path file = __FILE__;  // <root>/tests/common/shared_data.h
  std::vector<std::filesystem::path> bases = {std::filesystem::current_path()};
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec)
    bases.push_back(exe.parent_path().parent_path());
  for (const std::filesystem::path& base : bases) {
    const std::filesystem::path p = file.is_absolute() ? file : base / file;
    if (std::filesystem::exists(p))
      return p.parent_path().parent_path().parent_path();
  }
  return std::filesystem::current_path();
}

// <root>/../shared/data/<relative>
inline std::filesystem::path shared_data(const std::filesystem::path& relative) {
  return (source_root() / ".." / "shared" / "data" / relative).lexically_normal();
}

}  // namespace ti::test

// Skips the test, or fails it under CI, when `path` (shared data) is missing.
#define TI_REQUIRE_SHARED_DATA(path)                   \
  do {                                                 \
    if (!std::filesystem::exists(path)) {              \
      const char* ci = std::getenv("CI");              \
      if (ci && std::string(ci) == "true")             \
        FAIL() << "missing test data: " << (path);     \
      GTEST_SKIP() << "missing test data: " << (path); \
    }                                                  \
  } while (0)
