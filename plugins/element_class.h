// What every element's class_init and finalize write the same way: the "sink" and "src" pads of
// a one-in, one-out element, the metadata with the project as author, a finalize that frees the
// element's Impl, and the transform_caps of a transform between two media types.
// Thread-safety: class_init and finalize only, as GObject calls them.
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

#include "gst/caps.h"
#include "gst/pad_template.h"

namespace ti::plugin {

inline constexpr const char* kAuthor = "The teleimmersion developers";

// The ALWAYS pads "sink" and "src" of an element with one input and one output.
inline void add_sink_and_src(GstElementClass* klass, const char* sink_caps, const char* src_caps) {
  ti::gst::add_pad_template(klass, "sink", GST_PAD_SINK, GST_PAD_ALWAYS, sink_caps);
  ti::gst::add_pad_template(klass, "src", GST_PAD_SRC, GST_PAD_ALWAYS, src_caps);
}

// The element's long name, classification ("Codec/Decoder/Video") and one-sentence description.
inline void set_metadata(GstElementClass* klass, const char* long_name, const char* classification,
                         const char* description) {
  gst_element_class_set_static_metadata(klass, long_name, classification, description, kAuthor);
}

// The finalize of an element whose instance owns an `Impl* impl` (made in its instance init):
// deletes the Impl and chains up to the parent class, `&<type_name>_parent_class` of
// G_DEFINE_TYPE.
template <class Element, gpointer* parent_class>
void finalize_impl(GObject* object) {
  delete reinterpret_cast<Element*>(object)->impl;
  G_OBJECT_CLASS(*parent_class)->finalize(object);
}

// The transform_caps of a GstBaseTransform whose sink pad carries `sink_type` and src pad
// `src_type`, both with the same fields (size, rate, cluster, calibration: whichever the caps
// have): the caps on one pad are the other pad's media type with every field kept.
//   trans_class->transform_caps =
//       ti::plugin::transform_media_type<ti::gst::kRgbdMediaType, ti::gst::kRgbdRlezMediaType>;
template <const char* const& sink_type, const char* const& src_type>
GstCaps* transform_media_type(GstBaseTransform*, GstPadDirection direction, GstCaps* caps,
                              GstCaps* filter) {
  return ti::gst::cluster_caps_as(caps, direction == GST_PAD_SINK ? src_type : sink_type, filter);
}

}  // namespace ti::plugin
