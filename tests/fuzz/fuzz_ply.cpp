// libFuzzer target for the PLY reader. Besides "no crash, no out-of-bounds read" (run it with
// AddressSanitizer) it checks two properties of every input the reader accepts: it consumed no
// more than it was given, and the cloud survives a write/read round trip bit for bit.
// Build and run: docs/architecture.md, "Fuzzing".
#include <cstdint>
#include <cstring>

#include "io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (bool end_of_data : {true, false}) {
    const auto r = ti::io::read_ply({data, size}, end_of_data);
    if (r.status != ti::io::PlyStatus::kComplete)
      continue;
    if (r.consumed > size)
      __builtin_trap();
    if (r.cloud.empty())
      continue;
    const auto bytes = ti::io::write_ply(r.cloud, {ti::io::PlyFormat::kBinaryBigEndian, true, ""});
    const auto back = ti::io::read_ply(bytes, true);
    if (back.status != ti::io::PlyStatus::kComplete || back.cloud.size() != r.cloud.size() ||
        back.cloud.has_cluster() != r.cloud.has_cluster() ||
        std::memcmp(back.cloud.xyz().data(), r.cloud.xyz().data(), r.cloud.xyz().size_bytes()) !=
            0 ||
        back.cloud.rgb().size() != r.cloud.rgb().size() ||
        !std::equal(back.cloud.rgb().begin(), back.cloud.rgb().end(), r.cloud.rgb().begin()))
      __builtin_trap();
  }
  return 0;
}
