// Pad templates from the caps strings of media_types.h, for class_init functions.
// Thread-safety: call from class_init only, as GStreamer requires.
#pragma once

#include <gst/gst.h>

namespace ti::gst {

// Adds a pad template named `name` whose caps are parsed from `caps`; its pads are of `pad_type`
// when one is given (GST_TYPE_AGGREGATOR_PAD for an aggregator's).
inline void add_pad_template(GstElementClass* klass, const char* name, GstPadDirection direction,
                             GstPadPresence presence, const char* caps,
                             GType pad_type = G_TYPE_NONE) {
  g_autoptr(GstCaps) parsed = gst_caps_from_string(caps);
  gst_element_class_add_pad_template(
      klass, pad_type == G_TYPE_NONE
                 ? gst_pad_template_new(name, direction, presence, parsed)
                 : gst_pad_template_new_with_gtype(name, direction, presence, parsed, pad_type));
}

}  // namespace ti::gst
