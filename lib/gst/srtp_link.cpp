#include "srtp_link.h"

#include "core/error.h"

namespace ti::gst {

namespace {

std::string step(const SrtpLink& link, const char* element, const std::string& name,
                 const std::string& extra = "") {
  if (!link.secure())
    return "";
  if (link.key_file.find_first_of("\"\\") != std::string::npos)
    throw core::Error(link.key_file +
                      ": a key file path with a '\"' or '\\' in it, which a "
                      "pipeline description cannot hold; move the file");
  return std::string(element) + " name=" + name + " key-file=\"" + link.key_file +
         "\" suite=" + link.suite + extra + " ! ";
}

}  // namespace

std::string srtp_protect_step(const SrtpLink& link, const std::string& name) {
  return step(
      link, "tisrtpenc", name,
      link.rekey_delay_ms >= 0 ? " rekey-delay=" + std::to_string(link.rekey_delay_ms) : "");
}

std::string srtp_unprotect_step(const SrtpLink& link, const std::string& name) {
  return step(link, "tisrtpdec", name);
}

std::string rtp_media_type(const SrtpLink& link, bool rtcp) {
  if (link.secure())
    return rtcp ? "application/x-srtcp" : "application/x-srtp";
  return rtcp ? "application/x-rtcp" : "application/x-rtp";
}

}  // namespace ti::gst
