// An aggregator pad that owns a C++ `State`, default-constructed with the pad and deleted when the
// pad is finalized: an element's per-input state kept on its request pad, so that it lives and
// dies with the pad (GObject runs no C++ constructors, hence the pointer). The GType is registered
// on first use under the name State::kPadTypeName, which gst-inspect shows for the pad template.
//   struct PadState { static constexpr const char* kPadTypeName = "TiFusePad"; ... };
//   using FusePad = ti::gst::StatePad<PadState>;
//   gst_pad_template_new_with_gtype(..., FusePad::type());  // in class_init
//   FusePad::of(pad)->state()                               // in the element's callbacks
// Thread-safety: the type is registered once; the state is the element's to guard.
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

#include <type_traits>

namespace ti::gst {

template <class State>
class StatePad {
 public:
  static GType type() {
    static_assert(std::is_standard_layout_v<StatePad>,
                  "the instance struct starts with its parent");
    static const GType type = g_type_register_static_simple(
        GST_TYPE_AGGREGATOR_PAD, State::kPadTypeName, sizeof(GstAggregatorPadClass), class_init,
        sizeof(StatePad), instance_init, GTypeFlags(0));
    return type;
  }
  // `pad` as a StatePad: a critical warning and nullptr when it is not one.
  static StatePad* of(gpointer pad) { return G_TYPE_CHECK_INSTANCE_CAST(pad, type(), StatePad); }

  GstAggregatorPad* agg() { return &parent_; }
  State& state() const { return *state_; }

 private:
  GstAggregatorPad parent_;
  State* state_;

  static inline GObjectClass* parent_class_ = nullptr;
  static void class_init(gpointer klass, gpointer) {
    parent_class_ = G_OBJECT_CLASS(g_type_class_peek_parent(klass));
    G_OBJECT_CLASS(klass)->finalize = finalize;
  }
  static void instance_init(GTypeInstance* instance, gpointer) {
    reinterpret_cast<StatePad*>(instance)->state_ = new State();
  }
  static void finalize(GObject* object) {
    delete reinterpret_cast<StatePad*>(object)->state_;
    parent_class_->finalize(object);
  }
};

}  // namespace ti::gst
