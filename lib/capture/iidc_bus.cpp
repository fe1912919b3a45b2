#include "iidc_bus.h"

#include <dc1394/dc1394.h>

#include <algorithm>
#include <string>

#include "core/error.h"
#include "iidc_config.h"

namespace ti::capture {

struct IidcBus::Context {
  dc1394_t* dc = nullptr;
  ~Context() {
    if (dc)
      dc1394_free(dc);
  }
};

namespace {

struct CameraCloser {
  void operator()(dc1394camera_t* c) const { dc1394_camera_free(c); }
};
using CameraHandle = std::unique_ptr<dc1394camera_t, CameraCloser>;

void check(dc1394error_t err, std::uint64_t guid, const char* what) {
  if (err != DC1394_SUCCESS)
    throw core::Error("IIDC camera " + format_guid(guid) + ": cannot " + what + ": " +
                      dc1394_error_get_string(err));
}

dc1394trigger_mode_t trigger_mode(int mode) {
  // libdc1394 numbers the modes it knows consecutively: 0..5, then 14 and 15.
  const int index = mode <= 5 ? mode : mode - 14 + 6;
  return static_cast<dc1394trigger_mode_t>(DC1394_TRIGGER_MODE_MIN + index);
}

}  // namespace

IidcBus::IidcBus() : context_(std::make_unique<Context>()) {
  context_->dc = dc1394_new();
  if (!context_->dc)
    throw core::Error("libdc1394 could not be initialised (no IEEE 1394 bus driver?)");
}

IidcBus::~IidcBus() = default;

std::vector<std::uint64_t> IidcBus::camera_guids() {
  dc1394camera_list_t* list = nullptr;
  const dc1394error_t err = dc1394_camera_enumerate(context_->dc, &list);
  if (err != DC1394_SUCCESS)
    throw core::Error(std::string("cannot list the IIDC cameras: ") + dc1394_error_get_string(err));
  std::vector<std::uint64_t> guids;
  for (std::uint32_t i = 0; list && i < list->num; ++i)
    if (std::find(guids.begin(), guids.end(), list->ids[i].guid) == guids.end())
      guids.push_back(list->ids[i].guid);
  if (list)
    dc1394_camera_free_list(list);
  return guids;
}

void IidcBus::set_trigger(std::uint64_t guid, const std::optional<core::Trigger>& trigger) {
  if (trigger && !is_iidc_trigger_mode(trigger->mode))
    throw core::Error("IIDC camera " + format_guid(guid) + ": trigger mode " +
                      std::to_string(trigger->mode) + " is not an IIDC trigger mode");
  if (trigger && (trigger->source < 0 || trigger->source > 3))
    throw core::Error("IIDC camera " + format_guid(guid) + ": trigger source " +
                      std::to_string(trigger->source) + " is not 0..3");
  CameraHandle cam(dc1394_camera_new(context_->dc, guid));
  if (!cam)
    throw core::Error("IIDC camera " + format_guid(guid) + ": cannot open it");
  if (!trigger) {
    check(dc1394_external_trigger_set_power(cam.get(), DC1394_OFF), guid,
          "switch the external trigger off");
    return;
  }
  check(dc1394_external_trigger_set_mode(cam.get(), trigger_mode(trigger->mode)), guid,
        "set the trigger mode");
  dc1394trigger_sources_t sources{};
  const dc1394error_t err = dc1394_external_trigger_get_supported_sources(cam.get(), &sources);
  const auto wanted =
      static_cast<dc1394trigger_source_t>(DC1394_TRIGGER_SOURCE_0 + trigger->source);
  const bool listed = err == DC1394_SUCCESS && sources.num > 0;
  if (listed) {
    if (std::find(sources.sources, sources.sources + sources.num, wanted) ==
        sources.sources + sources.num)
      throw core::Error("IIDC camera " + format_guid(guid) + ": has no trigger source " +
                        std::to_string(trigger->source));
    check(dc1394_external_trigger_set_source(cam.get(), wanted), guid, "set the trigger source");
  } else if (trigger->source != 0) {
    throw core::Error("IIDC camera " + format_guid(guid) +
                      ": lists no trigger sources, so only source 0 can be used");
  }
  check(dc1394_external_trigger_set_power(cam.get(), DC1394_ON), guid,
        "switch the external trigger on");
}

}  // namespace ti::capture
