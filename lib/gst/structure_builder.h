// Sets a GstStructure's fields with each field's C++ type checked at compile time, in place of
// gst_structure_new / gst_structure_set's variadic lists (where a value of the wrong width is
// undefined behaviour): statistics properties and element messages.
//   GstStructure* s = StructureBuilder("stats").set("frames", n).set("mean-ms", ms).take();
//   Fields(s).set("late", late);   // more fields on a structure the caller owns
// Pass bool for a boolean field (gboolean is an int).
// Thread-safety: value types; one belongs to one thread.
#pragma once

#include <gst/gst.h>

#include <string>

namespace ti::gst {

// Sets fields of a structure it does not own.
class Fields {
 public:
  explicit Fields(GstStructure* s) : s_(s) {}

  Fields& set(const std::string& field, guint64 v) { return put(field, G_TYPE_UINT64, v); }
  Fields& set(const std::string& field, gint64 v) { return put(field, G_TYPE_INT64, v); }
  Fields& set(const std::string& field, gint v) { return put(field, G_TYPE_INT, v); }
  Fields& set(const std::string& field, guint v) { return put(field, G_TYPE_UINT, v); }
  Fields& set(const std::string& field, double v) { return put(field, G_TYPE_DOUBLE, v); }
  Fields& set(const std::string& field, bool v) { return put(field, G_TYPE_BOOLEAN, gboolean(v)); }
  Fields& set(const std::string& field, const char* v) { return put(field, G_TYPE_STRING, v); }
  Fields& set(const std::string& field, const std::string& v) { return set(field, v.c_str()); }
  // Any other type (float, long long, a pointer) is a mistake: say which type it is meant to be.
  template <class T>
  Fields& set(const std::string& field, T v) = delete;

  GstStructure* get() const { return s_; }

 private:
  GstStructure* s_;

  template <class V>
  Fields& put(const std::string& field, GType type, V v) {
    gst_structure_set(s_, field.c_str(), type, v, nullptr);
    return *this;
  }
};

// Owns a new structure until take().
class StructureBuilder {
 public:
  explicit StructureBuilder(const char* name) : fields_(gst_structure_new_empty(name)) {}
  ~StructureBuilder() {
    if (fields_.get())
      gst_structure_free(fields_.get());
  }
  StructureBuilder(const StructureBuilder&) = delete;
  StructureBuilder& operator=(const StructureBuilder&) = delete;

  template <class T>
  StructureBuilder& set(const std::string& field, T&& v) {
    fields_.set(field, std::forward<T>(v));
    return *this;
  }
  // The structure; the builder is empty afterwards.
  GstStructure* take() {
    GstStructure* s = fields_.get();
    fields_ = Fields(nullptr);
    return s;
  }

 private:
  Fields fields_;
};

}  // namespace ti::gst
