// A scoped GST_OBJECT_LOCK, and a copy of a value taken under it: the form every element uses
// for its settings and statistics, so that no early return can leave an object locked.
// Thread-safety: the lock is the object's own; one ObjectLock belongs to one thread.
#pragma once

#include <gst/gst.h>

namespace ti::gst {

class ObjectLock {
 public:
  explicit ObjectLock(gpointer object) : object_(GST_OBJECT(object)) { GST_OBJECT_LOCK(object_); }
  ~ObjectLock() { GST_OBJECT_UNLOCK(object_); }
  ObjectLock(const ObjectLock&) = delete;
  ObjectLock& operator=(const ObjectLock&) = delete;

 private:
  GstObject* object_;
};

// `value` copied while `object`'s lock is held (settings read once per buffer or at start).
template <class T>
T locked_copy(gpointer object, const T& value) {
  const ObjectLock lock(object);
  return value;
}

// Runs `f` with `object`'s lock held and returns what it returns.
template <class F>
auto with_lock(gpointer object, F&& f) {
  const ObjectLock lock(object);
  return f();
}

}  // namespace ti::gst
