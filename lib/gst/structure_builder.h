// Builds a GstStructure field by field with the field's C++ type checked at compile time, in
// place of gst_structure_new's variadic list (where a value of the wrong width is undefined
// behaviour): statistics properties and element messages.
// Thread-safety: a value type; one builder belongs to one thread.
#pragma once

#include <gst/gst.h>

#include <cstdint>
#include <string>

namespace ti::gst {

class StructureBuilder {
 public:
  explicit StructureBuilder(const char* name) : s_(gst_structure_new_empty(name)) {}
  // Adds to an existing structure (owned by the caller until take()).
  explicit StructureBuilder(GstStructure* existing) : s_(existing) {}
  ~StructureBuilder() {
    if (s_)
      gst_structure_free(s_);
  }
  StructureBuilder(const StructureBuilder&) = delete;
  StructureBuilder& operator=(const StructureBuilder&) = delete;

  StructureBuilder& set(const std::string& field, guint64 v) {
    return put(field, G_TYPE_UINT64, v);
  }
  StructureBuilder& set(const std::string& field, gint64 v) { return put(field, G_TYPE_INT64, v); }
  StructureBuilder& set(const std::string& field, gint v) { return put(field, G_TYPE_INT, v); }
  StructureBuilder& set(const std::string& field, guint v) { return put(field, G_TYPE_UINT, v); }
  StructureBuilder& set(const std::string& field, double v) { return put(field, G_TYPE_DOUBLE, v); }
  StructureBuilder& set(const std::string& field, bool v) {
    return put(field, G_TYPE_BOOLEAN, gboolean(v));
  }
  StructureBuilder& set(const std::string& field, const char* v) {
    return put(field, G_TYPE_STRING, v);
  }
  StructureBuilder& set(const std::string& field, const std::string& v) {
    return set(field, v.c_str());
  }
  // Any other type (float, long long, a pointer) is a mistake: say which type it is meant to be.
  template <class T>
  StructureBuilder& set(const std::string& field, T v) = delete;

  GstStructure* get() const { return s_; }
  // The structure; the builder is empty afterwards.
  GstStructure* take() {
    GstStructure* s = s_;
    s_ = nullptr;
    return s;
  }

 private:
  template <class V>
  StructureBuilder& put(const std::string& field, GType type, V v) {
    gst_structure_set(s_, field.c_str(), type, v, nullptr);
    return *this;
  }

  GstStructure* s_;
};

}  // namespace ti::gst
