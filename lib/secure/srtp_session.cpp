#include "srtp_session.h"

#include <srtp2/srtp.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <unordered_set>
#include <vector>

#include "core/error.h"

namespace ti::secure {

namespace {

constexpr std::size_t kMaxKnownSenders = 4096;

void init_libsrtp() {
  static std::once_flag once;
  static srtp_err_status_t status = srtp_err_status_ok;
  std::call_once(once, [] { status = srtp_init(); });
  if (status != srtp_err_status_ok)
    throw core::Error("libsrtp does not start (error " + std::to_string(int(status)) + ")");
}

void set_crypto(SrtpSuite suite, srtp_crypto_policy_t* p) {
  switch (suite) {
    case SrtpSuite::aes_cm_128_hmac_sha1_80:
      srtp_crypto_policy_set_aes_cm_128_hmac_sha1_80(p);
      break;
    case SrtpSuite::aes_256_cm_hmac_sha1_80:
      srtp_crypto_policy_set_aes_cm_256_hmac_sha1_80(p);
      break;
    case SrtpSuite::aead_aes_128_gcm:
      srtp_crypto_policy_set_aes_gcm_128_16_auth(p);
      break;
    case SrtpSuite::aead_aes_256_gcm:
      srtp_crypto_policy_set_aes_gcm_256_16_auth(p);
      break;
  }
}

std::uint32_t read_u32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

// The problem with a packet before any key is tried, or empty; `ssrc` gets its SSRC.
const char* header_problem(std::span<const std::uint8_t> packet, bool rtcp, std::uint32_t& ssrc) {
  if (packet.size() < (rtcp ? 8u : 12u))
    return "shorter than an RTP or RTCP header";
  if ((packet[0] >> 6) != 2)
    return "not RTP version 2";
  ssrc = read_u32(packet.data() + (rtcp ? 4 : 8));
  if (!rtcp && packet.size() < 12u + 4u * (packet[0] & 0x0f))
    return "shorter than its RTP header";
  return nullptr;
}

}  // namespace

bool is_rtcp(std::span<const std::uint8_t> packet) {
  return packet.size() >= 2 && packet[1] >= 192 && packet[1] <= 223;
}

const char* drop_name(SrtpDrop drop) {
  switch (drop) {
    case SrtpDrop::malformed:
      return "malformed";
    case SrtpDrop::unknown_sender:
      return "unknown-sender";
    case SrtpDrop::forged:
      return "forged";
    case SrtpDrop::replayed:
      return "replayed";
  }
  return "?";
}

// One libsrtp session with one master key, for every SSRC of one direction.
struct detail::SrtpContext {
  SrtpContext(SrtpSuite suite, const MasterKey& master_key, bool inbound, unsigned window)
      : key(master_key) {
    init_libsrtp();
    if (key.bytes().size() != master_key_bytes(suite))
      throw core::Error(std::string(suite_name(suite)) + " needs a key of " +
                        std::to_string(master_key_bytes(suite)) + " bytes, not " +
                        std::to_string(key.bytes().size()));
    srtp_policy_t policy;
    std::memset(&policy, 0, sizeof policy);
    set_crypto(suite, &policy.rtp);
    set_crypto(suite, &policy.rtcp);
    policy.ssrc.type = inbound ? ssrc_any_inbound : ssrc_any_outbound;
    // libsrtp derives its session keys from the master key and keeps no pointer to it.
    std::vector<std::uint8_t> copy = key.bytes();
    policy.key = copy.data();
    policy.window_size = inbound ? window : 0;
    policy.allow_repeat_tx = 0;
    const srtp_err_status_t status = srtp_create(&session, &policy);
    std::fill(copy.begin(), copy.end(), 0);
    if (status != srtp_err_status_ok)
      throw core::Error(
          "libsrtp cannot make a session for " + std::string(suite_name(suite)) + " (error " +
          std::to_string(int(status)) +
          (status == srtp_err_status_bad_param ? ": not built with this suite)" : ")"));
  }
  ~SrtpContext() {
    if (session)
      srtp_dealloc(session);
  }
  SrtpContext(const SrtpContext&) = delete;
  SrtpContext& operator=(const SrtpContext&) = delete;

  MasterKey key;
  srtp_t session = nullptr;
};

SrtpSender::SrtpSender(SrtpSuite suite, const MasterKey& key)
    : suite_(suite), session_(std::make_unique<detail::SrtpContext>(suite, key, false, 0)) {}

SrtpSender::~SrtpSender() = default;

void SrtpSender::rekey(const MasterKey& key) {
  for (const MasterKey& k : used_)
    if (k == key)
      throw core::Error("a key this sender has used before: a key is used once");
  if (session_->key == key)
    return;
  auto next = std::make_unique<detail::SrtpContext>(suite_, key, false, 0);
  used_.push_back(session_->key);
  session_ = std::move(next);
  ++rekeys_;
}

std::size_t SrtpSender::protect(std::uint8_t* packet, std::size_t size) {
  const std::span<const std::uint8_t> bytes(packet, size);
  const bool rtcp = is_rtcp(bytes);
  std::uint32_t ssrc = 0;
  if (const char* problem = header_problem(bytes, rtcp, ssrc))
    throw core::Error(std::string("cannot protect a packet ") + problem);
  if (size > 65535)
    throw core::Error("cannot protect a packet of " + std::to_string(size) + " bytes");
  int length = int(size);
  const srtp_err_status_t status = rtcp ? srtp_protect_rtcp(session_->session, packet, &length)
                                        : srtp_protect(session_->session, packet, &length);
  if (status != srtp_err_status_ok)
    throw core::Error(
        std::string("libsrtp cannot protect an ") + (rtcp ? "RTCP" : "RTP") + " packet of SSRC " +
        std::to_string(ssrc) + " (error " + std::to_string(int(status)) +
        (status == srtp_err_status_replay_fail ? ": a sequence number sent twice)" : ")"));
  ++packets_;
  return std::size_t(length);
}

SrtpReceiver::SrtpReceiver(SrtpSuite suite, const MasterKey& key, std::uint64_t key_grace_ns,
                           unsigned window)
    : suite_(suite), grace_ns_(key_grace_ns), window_(std::clamp(window, 64u, 32767u)) {
  keys_[0] = std::make_unique<detail::SrtpContext>(suite, key, true, window_);
  stats_.keys_accepted = 1;
}

SrtpReceiver::~SrtpReceiver() = default;

bool SrtpReceiver::add_key(const MasterKey& key) {
  detail::SrtpContext* newest = keys_[1] ? keys_[1].get() : keys_[0].get();
  if (newest->key == key)
    return false;
  bool before = keys_[1] && keys_[0]->key == key;  // the older of two: going back
  for (const MasterKey& k : retired_)
    before = before || k == key;
  if (before)
    throw core::Error("a key accepted before and since replaced: a key is used once");
  auto session = std::make_unique<detail::SrtpContext>(suite_, key, true, window_);
  if (keys_[1] && retire_at_ns_) {
    // The newer key is in use: the older goes now, the new one waits beside it.
    retired_.push_back(keys_[0]->key);
    keys_[0] = std::move(keys_[1]);
    retire_at_ns_.reset();
  } else if (keys_[1]) {
    retired_.push_back(keys_[1]->key);  // never used, but read: not to come back either
  }
  keys_[1] = std::move(session);
  ++stats_.keys_added;
  stats_.keys_accepted = 2;
  return true;
}

void SrtpReceiver::retire_old_key(std::uint64_t now_ns) {
  if (!retire_at_ns_ || now_ns < *retire_at_ns_)
    return;
  retired_.push_back(keys_[0]->key);
  keys_[0] = std::move(keys_[1]);
  retire_at_ns_.reset();
  stats_.keys_accepted = 1;
}

// Long as one piece: the header check, up to two keys, then one branch per outcome.
SrtpVerdict SrtpReceiver::unprotect(std::span<std::uint8_t> packet, std::uint64_t now_ns) {
  ++stats_.packets;
  retire_old_key(now_ns);
  SrtpVerdict v;
  v.rtcp = is_rtcp(packet);
  if (header_problem(packet, v.rtcp, v.ssrc) || packet.size() > 65535) {
    v.drop = SrtpDrop::malformed;
    ++stats_.dropped[std::size_t(*v.drop)];
    return v;
  }
  // The key in use first: the newer one once it has authenticated a packet.
  const int first = keys_[1] && retire_at_ns_ ? 1 : 0;
  const int second = keys_[1] ? 1 - first : -1;
  std::vector<std::uint8_t> copy;
  if (second >= 0)
    copy.assign(packet.begin(), packet.end());  // a failed try may have changed the bytes
  auto attempt = [&](int k, int& length) {
    length = int(packet.size());
    srtp_t s = keys_[k]->session;
    return v.rtcp ? srtp_unprotect_rtcp(s, packet.data(), &length)
                  : srtp_unprotect(s, packet.data(), &length);
  };
  int length = 0;
  int used = first;
  srtp_err_status_t status = attempt(first, length);
  const auto failed_auth = [](srtp_err_status_t s) {
    return s == srtp_err_status_auth_fail || s == srtp_err_status_cipher_fail;
  };
  // Any failure under one key may be a good packet under the other: also a "replay", which
  // libsrtp finds before it authenticates (a sender's new session under the new key counts its
  // SRTCP index from 0 again, below what the old key's session has seen).
  if (status != srtp_err_status_ok && second >= 0) {
    std::copy(copy.begin(), copy.end(), packet.begin());
    const srtp_err_status_t other = attempt(second, length);
    if (other == srtp_err_status_ok || failed_auth(status)) {
      status = other;
      used = second;
    }
  }
  const bool known = senders_.count(v.ssrc) > 0;
  if (status == srtp_err_status_replay_fail || status == srtp_err_status_replay_old) {
    v.drop = SrtpDrop::replayed;
  } else if (failed_auth(status)) {
    v.drop = known ? SrtpDrop::forged : SrtpDrop::unknown_sender;
  } else if (status != srtp_err_status_ok) {
    v.drop = SrtpDrop::malformed;
  }
  if (v.drop) {
    ++stats_.dropped[std::size_t(*v.drop)];
    return v;
  }
  ++stats_.passed;
  v.size = std::size_t(length);
  if (used == 1 && !retire_at_ns_) {
    retire_at_ns_ = now_ns + grace_ns_;
    v.rollover = true;
    ++stats_.rollovers;
  }
  if (!known) {
    v.new_sender = true;
    ++stats_.senders;
    if (senders_.size() < kMaxKnownSenders)
      senders_.insert(v.ssrc);
  }
  return v;
}

}  // namespace ti::secure
