// PLY reading and writing for point clouds (format: docs/ply.md).
//
// The reader takes PLY as common tools write it: ASCII, binary little- and big-endian; any numeric
// type for x, y, z; colour as uchar red/green/blue (or r/g/b, diffuse_red/...), as ushort or as
// float in [0, 1], or PCL's packed `rgb`/`rgba`; an optional integer `cluster` property; any other
// property, list or element is skipped. It never trusts a declared count: memory grows only with
// data actually present, and every read is bounds-checked.
//
// Thread-safety: free functions without shared state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/point_cloud.h"

namespace ti::io {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyWriteOptions {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  bool write_cluster = true;  // add `property uchar cluster` when the cloud has cluster indices
  std::string comment;        // one line, optional
};

// Serialises `cloud` as a PLY file. ASCII output prints the shortest decimal that reads back to
// the same float, so every format round-trips exactly.
std::vector<std::uint8_t> write_ply(const core::PointCloud& cloud,
                                    const PlyWriteOptions& options = {});

enum class PlyStatus {
  kComplete,  // a whole file was read; `consumed` bytes belong to it
  kNeedMore,  // the data so far is a valid prefix of a PLY file
  kError,     // the data is not a (valid) PLY file; see `error`
};

struct PlyReadResult {
  PlyStatus status = PlyStatus::kError;
  core::PointCloud cloud;     // valid when kComplete
  std::size_t consumed = 0;   // bytes of the file, when kComplete
  std::size_t min_bytes = 0;  // kNeedMore: a lower bound of the whole file's size, once known
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  std::string error;  // kError: what is wrong, for a user
};

// Reads one PLY file from the start of `data`.
// With `end_of_data` the file must be complete in `data` (a short file is an error, "truncated");
// without it a short but valid prefix gives kNeedMore, for callers that accumulate a stream.
// Bytes after the file (in `data`) are left alone; see `consumed`.
PlyReadResult read_ply(std::span<const std::uint8_t> data, bool end_of_data);

}  // namespace ti::io
