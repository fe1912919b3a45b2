// An element's pads as owning references: a snapshot of its sink pads taken under its object
// lock, so that the streaming thread or a property read can go through them while pads are
// requested and released (a pad released meanwhile stays valid until its reference goes).
// Thread-safety: a PadRef belongs to one thread; sink_pads takes the element's object lock.
#pragma once

#include <gst/gst.h>

#include <vector>

#include "gst/object_lock.h"

namespace ti::gst {

// One reference to a pad whose instance struct is T (GstPad, GstAggregatorPad, StatePad<...>).
template <class T>
class PadRef {
 public:
  explicit PadRef(T* pad) : pad_(static_cast<T*>(gst_object_ref(pad))) {}
  PadRef(const PadRef& other) : PadRef(other.pad_) {}
  PadRef& operator=(const PadRef&) = delete;
  ~PadRef() { gst_object_unref(pad_); }

  T* get() const { return pad_; }
  T* operator->() const { return pad_; }

 private:
  T* pad_;
};

// `element`'s sink pads in their order, each referenced. Every sink pad must be a T: the gtype
// of the element's sink pad templates or one of its parents.
template <class T>
std::vector<PadRef<T>> sink_pads(GstElement* element) {
  std::vector<PadRef<T>> pads;
  const ObjectLock lock(element);
  for (GList* l = element->sinkpads; l; l = l->next)
    pads.emplace_back(static_cast<T*>(l->data));
  return pads;
}

}  // namespace ti::gst
