// GParamFlags every element's properties use (C++ needs the cast GObject's C headers leave out).
#pragma once

#include <gst/gst.h>

namespace ti::plugin {

// Settable in NULL and READY only (the value is read when streaming starts).
inline constexpr auto kReadyOnly =
    (GParamFlags)(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);
// Settable while playing (the value is read again for every buffer).
inline constexpr auto kPlaying =
    (GParamFlags)(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
// Read-only, e.g. the stats property.
inline constexpr auto kReadOnly = (GParamFlags)(G_PARAM_READABLE | G_PARAM_STATIC_STRINGS);

}  // namespace ti::plugin
