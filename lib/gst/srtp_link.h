// The pieces of a gst-launch description that protect a site link with SRTP (tisrtpenc,
// tisrtpdec; docs/security.md), or leave it in the clear: what the main job, the site receiver
// bin and the latency benchmark put around their UDP sinks and sources.
// Thread-safety: free functions without shared state.
#pragma once

#include <string>

namespace ti::gst {

struct SrtpLink {
  std::string key_file;                           // empty: in the clear
  std::string suite = "aes-cm-128-hmac-sha1-80";  // a tisrtpenc / tisrtpdec suite nick
  int rekey_delay_ms = -1;                        // tisrtpenc's rekey-delay (-1: its default)
  bool secure() const { return !key_file.empty(); }
};

// "tisrtpenc name=NAME key-file=\"FILE\" suite=SUITE ! " (or tisrtpdec), or "" in the clear: to
// put before a udpsink, or after a udpsrc. Throws core::Error for a key file path that a
// description cannot hold (a '"' or '\\' in it).
std::string srtp_protect_step(const SrtpLink& link, const std::string& name);
std::string srtp_unprotect_step(const SrtpLink& link, const std::string& name);

// The media type a udpsrc receives: "application/x-srtp" (or x-srtcp) on a secure link,
// "application/x-rtp" (or x-rtcp) in the clear.
std::string rtp_media_type(const SrtpLink& link, bool rtcp);

}  // namespace ti::gst
