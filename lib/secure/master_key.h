// SRTP master keys: the protection suites a site link can use, and the key files that hold a
// key (docs/security.md).
//
// A key file holds the master key and salt, base64-coded (RFC 4648), on one or more lines; lines
// starting with '#' are comments. It must be a regular file that only its owner (this user or
// root) can read and write, as ssh asks of its private keys:
//   (umask 077; head -c 30 /dev/urandom | base64 > site.key)
// makes one for the default suite. The key never appears on a command line or in a log.
//
// Thread-safety: free functions without shared state; a MasterKey is a value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ti::secure {

// The SRTP protection suites (RFC 3711, RFC 7714), by their SDES names (RFC 4568).
enum class SrtpSuite : int {
  aes_cm_128_hmac_sha1_80 = 0,  // AES-128 counter mode, HMAC-SHA1 with an 80-bit tag
  aes_256_cm_hmac_sha1_80 = 1,  // AES-256 counter mode, HMAC-SHA1 with an 80-bit tag
  aead_aes_128_gcm = 2,         // AES-128 in GCM, a 128-bit tag
  aead_aes_256_gcm = 3,         // AES-256 in GCM, a 128-bit tag
};
constexpr std::size_t kSrtpSuites = 4;

// "AES_CM_128_HMAC_SHA1_80", ... as in SDP.
std::string_view suite_name(SrtpSuite suite);
// The suite of an SDES name, or of the lower-case form with '-' ("aes-cm-128-hmac-sha1-80").
std::optional<SrtpSuite> suite_from_name(std::string_view name);
// Bytes of master key plus master salt: 30, 46, 28 and 44.
std::size_t master_key_bytes(SrtpSuite suite);

// A master key and salt. Its bytes are wiped when it goes.
class MasterKey {
 public:
  MasterKey() = default;
  explicit MasterKey(std::vector<std::uint8_t> bytes) : bytes_(std::move(bytes)) {}
  MasterKey(const MasterKey& other) = default;
  MasterKey(MasterKey&& other) noexcept;
  MasterKey& operator=(const MasterKey& other);
  MasterKey& operator=(MasterKey&& other) noexcept;
  ~MasterKey();

  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  bool empty() const { return bytes_.empty(); }
  bool operator==(const MasterKey& other) const;

 private:
  void wipe();
  std::vector<std::uint8_t> bytes_;
};

// Base64 (RFC 4648, with padding) of `bytes`, and back. decode_base64 ignores white space and
// throws core::Error naming the first character that is not base64, or bad padding.
std::string encode_base64(const std::vector<std::uint8_t>& bytes);
std::vector<std::uint8_t> decode_base64(std::string_view text);

// The key in `text` (a key file's content), for `suite`. Throws core::Error, naming `name`, when it
// is not base64, is not the suite's length, or is one byte repeated.
MasterKey parse_key(std::string_view text, SrtpSuite suite, std::string_view name);

// Reads the key file at `path` for `suite`. Throws core::Error, naming the path, when it is not a
// regular file, others may read or write it, another user owns it, it is larger than 4 kB, or
// its content does not parse. The checks are made on the file opened, not on its name.
MasterKey read_key_file(const std::filesystem::path& path, SrtpSuite suite);

// The text of the secret file at `path` (a key or passphrase file), checked as read_key_file
// checks it; `what` names the kind of file in errors ("key file"). The caller wipes it after use.
std::string read_secret_file(const std::filesystem::path& path, std::string_view what);

// The passphrase in the passphrase file at `path`: its first line that is not a comment, without
// the white space around it, of 10 to 79 characters (SRT's limits). Checked as read_key_file
// checks a key file; throws core::Error naming the path.
std::string read_passphrase_file(const std::filesystem::path& path);

// A fresh random key for `suite` from the system's random source (getrandom). Throws core::Error
// when that fails.
MasterKey random_key(SrtpSuite suite);

// Writes `key` to a new file at `path`, readable and writable by its owner only, as read_key_file
// reads it. Throws core::Error when the file exists or cannot be written.
void write_key_file(const std::filesystem::path& path, const MasterKey& key, SrtpSuite suite);

}  // namespace ti::secure
