// An element's properties as a table: each property's GParamSpec and where its value lives, so
// that set_property / get_property are one line each and a property is declared in one place.
//
//   static ti::plugin::PropertyTable<Impl> properties;           // Impl has `Settings settings`
//   properties.add(klass, g_param_spec_double("voxel-size", ...), &Settings::voxel_m);
//   properties.add_read_only(klass, g_param_spec_boxed("stats", ...),
//                            [](const Impl& impl, GValue* v) { ... impl.stats ... });
//   gobject_class->set_property = ti::plugin::set_table_property<TiFoo, properties>;
//
// Values are read and written under the element's object lock. Properties whose setter must do
// more (parse, warn, refuse) use add() with their own functions, or stay in the element's own
// set_property, which calls set() / get() for the rest. A read-only property that must take
// other locks (its pads', a child's) is added with add_read_only_unlocked: it is read without
// the object lock, and given the element.
// Thread-safety: the table is filled in class_init and only read afterwards.
#pragma once

#include <gst/gst.h>

#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "gst/object_lock.h"

namespace ti::plugin {

// How a string property reads back while it is empty.
enum class EmptyString { kNull, kEmpty };

template <class Impl>
class PropertyTable {
 public:
  using Set = std::function<void(Impl&, const GValue*)>;
  using Get = std::function<void(const Impl&, GValue*)>;
  using UnlockedGet = std::function<void(GObject*, GValue*)>;

  // Installs `pspec` with its own functions; returns the property id.
  guint add(GObjectClass* klass, GParamSpec* pspec, Set set, Get get) {
    entries_.push_back({std::move(set), std::move(get), {}});
    const guint id = guint(entries_.size());
    g_object_class_install_property(klass, id, pspec);
    return id;
  }

  // A property stored in `Settings::*member` of `impl.settings` (int, guint, guint64, double,
  // bool, an enum, or std::string).
  template <class Settings, class M>
  guint add(GObjectClass* klass, GParamSpec* pspec, M Settings::*member,
            EmptyString empty = EmptyString::kNull) {
    return add(
        klass, pspec, [member](Impl& impl, const GValue* v) { read(v, impl.settings.*member); },
        [member, empty](const Impl& impl, GValue* v) { write(impl.settings.*member, v, empty); });
  }

  // The same for a member of a member of the settings (`impl.settings.*outer.*inner`).
  template <class Settings, class Sub, class M>
  guint add(GObjectClass* klass, GParamSpec* pspec, Sub Settings::*outer, M Sub::*inner,
            EmptyString empty = EmptyString::kNull) {
    return add(
        klass, pspec,
        [outer, inner](Impl& impl, const GValue* v) { read(v, (impl.settings.*outer).*inner); },
        [outer, inner, empty](const Impl& impl, GValue* v) {
          write((impl.settings.*outer).*inner, v, empty);
        });
  }

  guint add_read_only(GObjectClass* klass, GParamSpec* pspec, Get get) {
    return add(klass, pspec, Set(), std::move(get));
  }

  // A read-only property read without the object lock held; `get` takes the locks it needs.
  guint add_read_only_unlocked(GObjectClass* klass, GParamSpec* pspec, UnlockedGet get) {
    const guint id = add(klass, pspec, Set(), Get());
    entries_.back().unlocked_get = std::move(get);
    return id;
  }

  // false when `id` is not in the table (or has no setter).
  bool set(Impl& impl, guint id, const GValue* value) const {
    if (id == 0 || id > entries_.size() || !entries_[id - 1].set)
      return false;
    entries_[id - 1].set(impl, value);
    return true;
  }
  // false when `id` is not a property added with add_read_only_unlocked.
  bool get_unlocked(GObject* object, guint id, GValue* value) const {
    if (id == 0 || id > entries_.size() || !entries_[id - 1].unlocked_get)
      return false;
    entries_[id - 1].unlocked_get(object, value);
    return true;
  }
  bool get(const Impl& impl, guint id, GValue* value) const {
    if (id == 0 || id > entries_.size() || !entries_[id - 1].get)
      return false;
    entries_[id - 1].get(impl, value);
    return true;
  }

 private:
  struct Entry {
    Set set;
    Get get;
    UnlockedGet unlocked_get;
  };

  template <class M>
  static void read(const GValue* v, M& m) {
    if constexpr (std::is_same_v<M, bool>)
      m = g_value_get_boolean(v);
    else if constexpr (std::is_enum_v<M> || std::is_same_v<M, int>)  // an int may hold an enum
      m = M(G_VALUE_HOLDS_ENUM(v) ? g_value_get_enum(v) : g_value_get_int(v));
    else if constexpr (std::is_same_v<M, guint>)
      m = g_value_get_uint(v);
    else if constexpr (std::is_same_v<M, guint64>)
      m = g_value_get_uint64(v);
    else if constexpr (std::is_same_v<M, double>)
      m = g_value_get_double(v);
    else if constexpr (std::is_same_v<M, std::string>)
      m = g_value_get_string(v) ? g_value_get_string(v) : "";
    else
      static_assert(sizeof(M) == 0, "a property type the table does not know");
  }
  template <class M>
  static void write(const M& m, GValue* v, EmptyString empty) {
    if constexpr (std::is_same_v<M, bool>)
      g_value_set_boolean(v, m);
    else if constexpr (std::is_enum_v<M> || std::is_same_v<M, int>) {
      if (G_VALUE_HOLDS_ENUM(v))
        g_value_set_enum(v, int(m));
      else
        g_value_set_int(v, int(m));
    } else if constexpr (std::is_same_v<M, guint>)
      g_value_set_uint(v, m);
    else if constexpr (std::is_same_v<M, guint64>)
      g_value_set_uint64(v, m);
    else if constexpr (std::is_same_v<M, double>)
      g_value_set_double(v, m);
    else if constexpr (std::is_same_v<M, std::string>)
      g_value_set_string(v, m.empty() && empty == EmptyString::kNull ? nullptr : m.c_str());
    else
      static_assert(sizeof(M) == 0, "a property type the table does not know");
  }

  std::vector<Entry> entries_;
};

// GObject's set_property / get_property for an element `Element` (a struct whose `impl` points at
// its Impl) whose properties are all in `table`.
template <class Element, auto& table>
void set_table_property(GObject* object, guint id, const GValue* value, GParamSpec* pspec) {
  auto* self = reinterpret_cast<Element*>(object);
  const ti::gst::ObjectLock lock(self);
  if (!table.set(*self->impl, id, value))
    G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
}

template <class Element, auto& table>
void get_table_property(GObject* object, guint id, GValue* value, GParamSpec* pspec) {
  if (table.get_unlocked(object, id, value))
    return;
  auto* self = reinterpret_cast<Element*>(object);
  const ti::gst::ObjectLock lock(self);
  if (!table.get(*self->impl, id, value))
    G_OBJECT_WARN_INVALID_PROPERTY_ID(object, id, pspec);
}

}  // namespace ti::plugin
