#include "iidc_config.h"

#include <algorithm>
#include <cstdio>

#include "core/error.h"

namespace ti::capture {

namespace {

// "the reference camera", "the reference and colour cameras", "the a, b and c cameras".
std::string role_list(const std::vector<core::CameraRole>& roles) {
  std::string s = "the ";
  for (std::size_t i = 0; i < roles.size(); ++i) {
    if (i > 0)
      s += i + 1 == roles.size() ? " and " : ", ";
    s += core::role_name(roles[i]);
  }
  return s + (roles.size() == 1 ? " camera" : " cameras");
}

std::string cluster_prefix(int id) {
  return "cluster " + std::to_string(id) + ": ";
}

}  // namespace

std::optional<std::uint64_t> parse_guid(std::string_view text) {
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X'))
    text.remove_prefix(2);
  if (text.empty() || text.size() > 16)
    return std::nullopt;
  std::uint64_t v = 0;
  for (char c : text) {
    int d;
    if (c >= '0' && c <= '9')
      d = c - '0';
    else if (c >= 'a' && c <= 'f')
      d = c - 'a' + 10;
    else if (c >= 'A' && c <= 'F')
      d = c - 'A' + 10;
    else
      return std::nullopt;
    v = v << 4 | static_cast<std::uint64_t>(d);
  }
  return v;
}

std::string format_guid(std::uint64_t guid) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(guid));
  return text;
}

bool is_iidc_trigger_mode(int mode) {
  return (mode >= 0 && mode <= 5) || mode == 14 || mode == 15;
}

IidcCluster iidc_cluster(const core::Cluster& cluster) {
  IidcCluster out;
  out.id = cluster.id;
  out.trigger = cluster.trigger;
  std::vector<core::CameraRole> without;
  for (core::CameraRole role : core::kCameraRoles) {
    const std::string& text = cluster.guids[static_cast<int>(role)];
    if (text.empty()) {
      without.push_back(role);
      continue;
    }
    const std::optional<std::uint64_t> guid = parse_guid(text);
    if (!guid)
      throw core::Error(cluster_prefix(cluster.id) + "the " + std::string(core::role_name(role)) +
                        " camera's GUID '" + text +
                        "' is not an IEEE 1394 GUID (1 to 16 hexadecimal digits)");
    out.guids[static_cast<int>(role)] = *guid;
  }
  if (!without.empty())
    throw core::Error(cluster_prefix(cluster.id) + "no IEEE 1394 GUID for " + role_list(without) +
                      " in the rig file (a real cluster needs the GUID of every camera)");
  for (int a = 0; a < core::kCamerasPerCluster; ++a)
    for (int b = a + 1; b < core::kCamerasPerCluster; ++b)
      if (out.guids[a] == out.guids[b])
        throw core::Error(cluster_prefix(cluster.id) +
                          role_list({core::kCameraRoles[a], core::kCameraRoles[b]}) +
                          " have the same GUID " + format_guid(out.guids[a]));
  if (out.trigger && !is_iidc_trigger_mode(out.trigger->mode))
    throw core::Error(cluster_prefix(cluster.id) + "trigger mode " +
                      std::to_string(out.trigger->mode) +
                      " is not an IIDC trigger mode (0 to 5, 14 or 15)");
  return out;
}

std::string missing_cameras(const IidcCluster& cluster, const std::vector<std::uint64_t>& on_bus,
                            const std::string& bus_error) {
  std::vector<int> missing;
  for (int r = 0; r < core::kCamerasPerCluster; ++r)
    if (!bus_error.empty() ||
        std::find(on_bus.begin(), on_bus.end(), cluster.guids[r]) == on_bus.end())
      missing.push_back(r);
  if (missing.empty())
    return "";
  std::string s =
      cluster_prefix(cluster.id) + (missing.size() == 1 ? "IIDC camera " : "IIDC cameras ");
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (i > 0)
      s += ", ";
    s += format_guid(cluster.guids[missing[i]]) + " (" +
         std::string(core::role_name(core::kCameraRoles[missing[i]])) + ")";
  }
  s += " not found on the IEEE 1394 bus (";
  if (!bus_error.empty()) {
    s += "the bus cannot be read: " + bus_error;
  } else {
    s += std::to_string(on_bus.size()) + (on_bus.size() == 1 ? " camera found" : " cameras found");
    for (std::size_t i = 0; i < on_bus.size(); ++i)
      s += (i == 0 ? ": " : ", ") + format_guid(on_bus[i]);
  }
  return s + ")";
}

}  // namespace ti::capture
