// The IEEE 1394 bus through libdc1394: which IIDC cameras are connected, and their external
// trigger. Constructing an IidcBus opens libdc1394's context (it reads /dev/fw*); nothing else
// in the project touches the hardware.
//
// Errors are core::Error with libdc1394's reason, e.g. "cannot list the IIDC cameras: ...".
// Thread-safety: one instance belongs to one thread; instances are independent.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/rig.h"

namespace ti::capture {

class IidcBus {
 public:
  // Throws when libdc1394 cannot be initialised.
  IidcBus();
  ~IidcBus();
  IidcBus(const IidcBus&) = delete;
  IidcBus& operator=(const IidcBus&) = delete;

  // GUIDs of the cameras on the bus (one entry per GUID, in bus order).
  std::vector<std::uint64_t> camera_guids();

  // With a trigger: sets the camera's external trigger mode (is_iidc_trigger_mode()) and source
  // (0..3; a camera that lists no sources, as IIDC 1.30 cameras, accepts only source 0) and
  // switches the trigger on, so the camera takes a frame on each trigger pulse. Without one:
  // switches the external trigger off (the camera runs free at its frame rate). Throws naming
  // the GUID when the camera cannot be opened or refuses a setting.
  void set_trigger(std::uint64_t guid, const std::optional<core::Trigger>& trigger);

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

}  // namespace ti::capture
