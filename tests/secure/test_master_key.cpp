// Key files: base64, the suites' lengths, and the checks a key file must pass.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/error_of.h"
#include "core/error.h"
#include "secure/master_key.h"

namespace ti::secure {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> bytes_of(std::string_view s) {
  return {s.begin(), s.end()};
}

class KeyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ti-key-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text, mode_t mode) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    ::chmod(p.c_str(), mode);
    return p;
  }
  fs::path dir_;
};

TEST(Base64, Rfc4648Vectors) {
  const std::pair<const char*, const char*> cases[] = {{"", ""},
                                                       {"f", "Zg=="},
                                                       {"fo", "Zm8="},
                                                       {"foo", "Zm9v"},
                                                       {"foob", "Zm9vYg=="},
                                                       {"fooba", "Zm9vYmE="},
                                                       {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : cases) {
    EXPECT_EQ(encode_base64(bytes_of(plain)), coded);
    EXPECT_EQ(decode_base64(coded), bytes_of(plain)) << coded;
  }
  EXPECT_EQ(decode_base64("Zm9v\nYmFy\n"), bytes_of("foobar"));
}

TEST(Base64, RefusesWhatIsNotBase64) {
  EXPECT_ERROR_HAS(decode_base64("Zm9v!mFy"), "character 5 is not base64");
  EXPECT_ERROR_HAS(decode_base64("Zm9vY"), "not a whole number of bytes");
  EXPECT_ERROR_HAS(decode_base64("Zg==Zg=="), "after its '=' padding");
  EXPECT_ERROR_HAS(decode_base64("Zm9vYmFy===="), "not a whole number");
}

TEST(SrtpSuites, NamesAndLengths) {
  EXPECT_EQ(suite_name(SrtpSuite::aes_cm_128_hmac_sha1_80), "AES_CM_128_HMAC_SHA1_80");
  EXPECT_EQ(master_key_bytes(SrtpSuite::aes_cm_128_hmac_sha1_80), 30u);
  EXPECT_EQ(master_key_bytes(SrtpSuite::aes_256_cm_hmac_sha1_80), 46u);
  EXPECT_EQ(master_key_bytes(SrtpSuite::aead_aes_128_gcm), 28u);
  EXPECT_EQ(master_key_bytes(SrtpSuite::aead_aes_256_gcm), 44u);
  EXPECT_EQ(suite_from_name("aead-aes-128-gcm"), SrtpSuite::aead_aes_128_gcm);
  EXPECT_EQ(suite_from_name("AES_256_CM_HMAC_SHA1_80"), SrtpSuite::aes_256_cm_hmac_sha1_80);
  EXPECT_FALSE(suite_from_name("aes-128"));
}

TEST(MasterKeyText, TheSuiteDecidesTheLength) {
  const std::string thirty = encode_base64(random_key(SrtpSuite::aes_cm_128_hmac_sha1_80).bytes());
  EXPECT_EQ(parse_key("# made today\n" + thirty + "\n", SrtpSuite::aes_cm_128_hmac_sha1_80, "k")
                .bytes()
                .size(),
            30u);
  EXPECT_ERROR_HAS(parse_key(thirty, SrtpSuite::aead_aes_128_gcm, "site.key"),
                   "site.key: holds a key of 30 bytes; AEAD_AES_128_GCM needs 28");
  EXPECT_ERROR_HAS(parse_key("", SrtpSuite::aes_cm_128_hmac_sha1_80, "k"),
                   "holds a key of 0 bytes");
  const std::string zeros = encode_base64(std::vector<std::uint8_t>(30, 0));
  EXPECT_ERROR_HAS(parse_key(zeros, SrtpSuite::aes_cm_128_hmac_sha1_80, "k"), "one byte repeated");
  EXPECT_ERROR_HAS(parse_key("not a key: at all", SrtpSuite::aes_cm_128_hmac_sha1_80, "k"),
                   "k: the key is not base64");
}

TEST_F(KeyFileTest, WrittenKeysReadBack) {
  const MasterKey key = random_key(SrtpSuite::aes_cm_128_hmac_sha1_80);
  const fs::path p = dir_ / "site.key";
  write_key_file(p, key, SrtpSuite::aes_cm_128_hmac_sha1_80);
  EXPECT_EQ(fs::status(p).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_TRUE(read_key_file(p, SrtpSuite::aes_cm_128_hmac_sha1_80) == key);
  EXPECT_ERROR_HAS(write_key_file(p, key, SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "cannot make the key file");
  EXPECT_FALSE(random_key(SrtpSuite::aes_cm_128_hmac_sha1_80) == key);
}

TEST_F(KeyFileTest, AFileOthersCanReadIsRefused) {
  const std::string text =
      encode_base64(random_key(SrtpSuite::aes_cm_128_hmac_sha1_80).bytes()) + "\n";
  const fs::path open = write("open.key", text, 0644);
  EXPECT_ERROR_HAS(read_key_file(open, SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "open to others (mode 0644); only its owner may read it: chmod 600");
  const fs::path group = write("group.key", text, 0620);
  EXPECT_ERROR_HAS(read_key_file(group, SrtpSuite::aes_cm_128_hmac_sha1_80), "mode 0620");
  const fs::path mine = write("mine.key", text, 0400);
  EXPECT_EQ(read_key_file(mine, SrtpSuite::aes_cm_128_hmac_sha1_80).bytes().size(), 30u);
}

TEST_F(KeyFileTest, WhatIsNotAKeyFileIsRefused) {
  EXPECT_ERROR_HAS(read_key_file(dir_ / "missing.key", SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "missing.key: cannot open the key file: No such file");
  ::chmod(dir_.c_str(), 0700);
  EXPECT_ERROR_HAS(read_key_file(dir_, SrtpSuite::aes_cm_128_hmac_sha1_80), "not a regular file");
  const fs::path big = write("big.key", std::string(5000, 'A'), 0600);
  EXPECT_ERROR_HAS(read_key_file(big, SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "5000 bytes is too large for a key file");
  const fs::path short_key = write("short.key", "c2hvcnQ=\n", 0600);
  EXPECT_ERROR_HAS(read_key_file(short_key, SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "short.key: holds a key of 5 bytes; AES_CM_128_HMAC_SHA1_80 needs 30");
  EXPECT_ERROR_HAS(read_key_file("/dev/null", SrtpSuite::aes_cm_128_hmac_sha1_80),
                   "not a regular file");
}

TEST_F(KeyFileTest, PassphraseFiles) {
  const fs::path p =
      write("link.pass", "# the capture room's link\n  correct horse battery  \n", 0600);
  EXPECT_EQ(read_passphrase_file(p), "correct horse battery");
  const fs::path short_phrase = write("short.pass", "short\n", 0600);
  EXPECT_ERROR_HAS(read_passphrase_file(short_phrase),
                   "short.pass: holds a passphrase of 5 characters; it needs 10 to 79");
  const fs::path open = write("open.pass", "correct horse battery\n", 0640);
  EXPECT_ERROR_HAS(read_passphrase_file(open), "the passphrase file is open to others");
}

}  // namespace
}  // namespace ti::secure
