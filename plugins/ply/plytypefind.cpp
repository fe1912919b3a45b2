// Type finder for PLY files, so that `filesrc ! decodebin`-style auto-plugging and typefind
// recognise application/x-ply.
#include <gst/gst.h>

#include <cstring>

#include "elements.h"

static void ply_type_find(GstTypeFind* tf, gpointer /*user_data*/) {
  const guint8* data = gst_type_find_peek(tf, 0, 11);
  if (!data)
    return;
  // "ply" then a line break, then (possibly after comments) "format ".
  if (std::memcmp(data, "ply", 3) != 0 || (data[3] != '\n' && data[3] != '\r'))
    return;
  const guint first = data[3] == '\r' && data[4] == '\n' ? 5 : 4;
  const guint8* fmt = gst_type_find_peek(tf, first, 7);
  const bool has_format = fmt && std::memcmp(fmt, "format ", 7) == 0;
  gst_type_find_suggest_empty_simple(tf, has_format ? GST_TYPE_FIND_MAXIMUM : GST_TYPE_FIND_LIKELY,
                                     "application/x-ply");
}

GST_TYPE_FIND_REGISTER_DEFINE(ply, "application/x-ply", GST_RANK_PRIMARY, ply_type_find, "ply",
                              nullptr, nullptr, nullptr)
