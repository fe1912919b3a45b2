// libFuzzer target for the application/x-ti-cloud layout parser: any accepted buffer must have
// exactly the size its header implies, and every array must lie inside it.
#include <cstdint>

#include "gst/cloud_layout.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto view = ti::gst::parse_cloud_layout({data, size}, nullptr);
  if (!view)
    return 0;
  const std::size_t n = view->count;
  const std::uint8_t* end = data + size;
  if (view->xyz + 12 * n > end || view->rgb + 3 * n > end)
    __builtin_trap();
  if (view->has_cluster() && view->cluster + n != end)
    __builtin_trap();
  if (!view->has_cluster() && view->rgb + 3 * n != end)
    __builtin_trap();
  const auto cloud = view->to_cloud();
  if (cloud.size() != n)
    __builtin_trap();
  return 0;
}
