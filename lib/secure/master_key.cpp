#include "master_key.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string>

#include "core/error.h"

namespace ti::secure {

namespace {

struct SuiteInfo {
  std::string_view name;
  std::size_t key_bytes;
};
constexpr std::array<SuiteInfo, kSrtpSuites> kSuites = {{
    {"AES_CM_128_HMAC_SHA1_80", 30},
    {"AES_256_CM_HMAC_SHA1_80", 46},
    {"AEAD_AES_128_GCM", 28},
    {"AEAD_AES_256_GCM", 44},
}};

constexpr std::size_t kMaxKeyFileBytes = 4096;
constexpr std::string_view kAlphabet =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// Wipes memory in a way the compiler may not drop as a dead store.
void wipe_bytes(void* data, std::size_t size) {
  volatile auto* p = static_cast<volatile unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i)
    p[i] = 0;
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0)
      ::close(fd);
  }
};

std::string errno_text() {
  return std::strerror(errno);
}

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", unsigned(mode & 07777));
  return text;
}

}  // namespace

std::string_view suite_name(SrtpSuite suite) {
  return kSuites.at(std::size_t(suite)).name;
}

std::optional<SrtpSuite> suite_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kSrtpSuites; ++i) {
    const std::string_view n = kSuites[i].name;
    if (name.size() != n.size())
      continue;
    bool same = true;
    for (std::size_t c = 0; c < n.size() && same; ++c) {
      const char a = name[c];
      const char lower = char(a >= 'a' && a <= 'z' ? a - 'a' + 'A' : a);
      same = lower == n[c] || (a == '-' && n[c] == '_');
    }
    if (same)
      return SrtpSuite(i);
  }
  return std::nullopt;
}

std::size_t master_key_bytes(SrtpSuite suite) {
  return kSuites.at(std::size_t(suite)).key_bytes;
}

MasterKey::MasterKey(MasterKey&& other) noexcept : bytes_(std::move(other.bytes_)) {
  other.bytes_.clear();
}

MasterKey& MasterKey::operator=(const MasterKey& other) {
  if (this != &other) {
    wipe();
    bytes_ = other.bytes_;
  }
  return *this;
}

MasterKey& MasterKey::operator=(MasterKey&& other) noexcept {
  if (this != &other) {
    wipe();
    bytes_ = std::move(other.bytes_);
    other.bytes_.clear();
  }
  return *this;
}

MasterKey::~MasterKey() {
  wipe();
}

void MasterKey::wipe() {
  wipe_bytes(bytes_.data(), bytes_.size());
  bytes_.clear();
}

bool MasterKey::operator==(const MasterKey& other) const {
  if (bytes_.size() != other.bytes_.size())
    return false;
  unsigned char diff = 0;  // the same time whatever the bytes
  for (std::size_t i = 0; i < bytes_.size(); ++i)
    diff |= bytes_[i] ^ other.bytes_[i];
  return diff == 0;
}

std::string encode_base64(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = std::uint32_t(bytes[i]) << 16;
    if (n > 1)
      v |= std::uint32_t(bytes[i + 1]) << 8;
    if (n > 2)
      v |= bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += n > 1 ? kAlphabet[(v >> 6) & 63] : '=';
    out += n > 2 ? kAlphabet[v & 63] : '=';
  }
  return out;
}

std::vector<std::uint8_t> decode_base64(std::string_view text) {
  std::vector<std::uint8_t> out;
  std::uint32_t bits = 0;
  int have = 0;     // bits held
  int padding = 0;  // '=' seen
  std::size_t symbols = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r')
      continue;
    if (c == '=') {
      ++padding;
      ++symbols;
      continue;
    }
    const std::size_t v = kAlphabet.find(c);
    if (v == std::string_view::npos)
      throw core::Error("character " + std::to_string(i + 1) + " is not base64");
    if (padding > 0)
      throw core::Error("base64 goes on after its '=' padding");
    bits = (bits << 6) | std::uint32_t(v);
    have += 6;
    ++symbols;
    if (have >= 8) {
      have -= 8;
      out.push_back(std::uint8_t(bits >> have));
      bits &= (1u << have) - 1;
    }
  }
  const bool whole = symbols % 4 == 0;
  if (padding > 2 || !whole || (padding > 0 && bits != 0) || (padding == 0 && have != 0))
    throw core::Error("base64 of a length that is not a whole number of bytes (" +
                      std::to_string(symbols) + " symbols)");
  wipe_bytes(&bits, sizeof bits);
  return out;
}

MasterKey parse_key(std::string_view text, SrtpSuite suite, std::string_view name) {
  std::string key_text;
  std::size_t line_start = 0;
  while (line_start < text.size()) {
    std::size_t end = text.find('\n', line_start);
    if (end == std::string_view::npos)
      end = text.size();
    const std::string_view line = text.substr(line_start, end - line_start);
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string_view::npos && line[first] != '#')
      key_text.append(line);
    line_start = end + 1;
  }
  const std::string what(name);
  std::vector<std::uint8_t> bytes;
  try {
    bytes = decode_base64(key_text);
  } catch (const core::Error& e) {
    wipe_bytes(key_text.data(), key_text.size());
    throw core::Error(what + ": the key is not base64: " + e.what());
  }
  wipe_bytes(key_text.data(), key_text.size());
  MasterKey key(std::move(bytes));
  const std::size_t need = master_key_bytes(suite);
  if (key.bytes().size() != need)
    throw core::Error(what + ": holds a key of " + std::to_string(key.bytes().size()) + " bytes; " +
                      std::string(suite_name(suite)) + " needs " + std::to_string(need) +
                      " (master key and salt): make one with (umask 077; " + "head -c " +
                      std::to_string(need) + " /dev/urandom | base64 > FILE)");
  const auto& b = key.bytes();
  if (std::all_of(b.begin(), b.end(), [&](std::uint8_t v) { return v == b[0]; }))
    throw core::Error(what + ": the key is one byte repeated, not a random key");
  return key;
}

std::string read_secret_file(const std::filesystem::path& path, std::string_view what) {
  const std::string name = path.string();
  const std::string kind(what);
  Fd file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (file.fd < 0)
    throw core::Error(name + ": cannot open the " + kind + ": " + errno_text());
  struct stat st {};
  if (::fstat(file.fd, &st) != 0)
    throw core::Error(name + ": cannot read the " + kind + ": " + errno_text());
  if (!S_ISREG(st.st_mode))
    throw core::Error(name + ": the " + kind + " is not a regular file");
  if (st.st_uid != ::geteuid() && st.st_uid != 0)
    throw core::Error(name + ": the " + kind + " belongs to user " + std::to_string(st.st_uid) +
                      ", not to this user (" + std::to_string(::geteuid()) + ") or root");
  if ((st.st_mode & 077) != 0)
    throw core::Error(name + ": the " + kind + " is open to others (mode " +
                      octal_mode(st.st_mode) + "); only its owner may read it: chmod 600 " + name);
  if (st.st_size > off_t(kMaxKeyFileBytes))
    throw core::Error(name + ": " + std::to_string(st.st_size) + " bytes is too large for a " +
                      kind + " (at most " + std::to_string(kMaxKeyFileBytes) + ")");
  std::string text(kMaxKeyFileBytes + 1, '\0');
  std::size_t size = 0;
  while (size < text.size()) {
    const ssize_t n = ::read(file.fd, text.data() + size, text.size() - size);
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0) {
      wipe_bytes(text.data(), text.size());
      throw core::Error(name + ": cannot read the " + kind + ": " + errno_text());
    }
    if (n == 0)
      break;
    size += std::size_t(n);
  }
  if (size > kMaxKeyFileBytes) {
    wipe_bytes(text.data(), text.size());
    throw core::Error(name + ": the " + kind + " grew beyond " + std::to_string(kMaxKeyFileBytes) +
                      " bytes while it was read");
  }
  text.resize(size);  // shrinking keeps the buffer: nothing is copied
  return text;
}

MasterKey read_key_file(const std::filesystem::path& path, SrtpSuite suite) {
  std::string text = read_secret_file(path, "key file");
  try {
    MasterKey key = parse_key(text, suite, path.string());
    wipe_bytes(text.data(), text.size());
    return key;
  } catch (...) {
    wipe_bytes(text.data(), text.size());
    throw;
  }
}

std::string read_passphrase_file(const std::filesystem::path& path) {
  std::string text = read_secret_file(path, "passphrase file");
  std::string phrase;
  std::size_t start = 0;
  while (start < text.size() && phrase.empty()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos)
      end = text.size();
    const std::string_view line(text.data() + start, end - start);
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string_view::npos && line[first] != '#') {
      const std::size_t last = line.find_last_not_of(" \t\r");
      phrase.assign(line.substr(first, last - first + 1));
    }
    start = end + 1;
  }
  wipe_bytes(text.data(), text.size());
  if (phrase.size() < 10 || phrase.size() > 79) {
    const std::size_t n = phrase.size();
    wipe_bytes(phrase.data(), phrase.size());
    throw core::Error(path.string() + ": holds a passphrase of " + std::to_string(n) +
                      " characters; it needs 10 to 79: make one with (umask 077; head -c 30 " +
                      "/dev/urandom | base64 > FILE)");
  }
  return phrase;
}

MasterKey random_key(SrtpSuite suite) {
  std::vector<std::uint8_t> bytes(master_key_bytes(suite));
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      throw core::Error("cannot draw a random key: " + errno_text());
    got += std::size_t(n);
  }
  return MasterKey(std::move(bytes));
}

void write_key_file(const std::filesystem::path& path, const MasterKey& key, SrtpSuite suite) {
  const std::string name = path.string();
  Fd file;
  file.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (file.fd < 0)
    throw core::Error(name + ": cannot make the key file: " + errno_text());
  std::string text = "# an SRTP master key and salt for " + std::string(suite_name(suite)) +
                     " (docs/security.md)\n" + encode_base64(key.bytes()) + "\n";
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(file.fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0) {
      wipe_bytes(text.data(), text.size());
      throw core::Error(name + ": cannot write the key file: " + errno_text());
    }
    done += std::size_t(n);
  }
  wipe_bytes(text.data(), text.size());
  if (::fsync(file.fd) != 0)
    throw core::Error(name + ": cannot write the key file: " + errno_text());
}

}  // namespace ti::secure
