// tisrtpenc / tisrtpdec: packets protected and back, the same bytes; interoperation with
// GStreamer's own srtpenc and srtpdec (standard SRTP both ways); what is dropped and counted
// (no key, a wrong key, altered packets, replays, clear RTP); key files refused; the key
// roll-over losing no packet.
#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gst/rtp/rtp.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/element_harness.h"
#include "secure/master_key.h"

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;
using ti::secure::MasterKey;
using ti::secure::SrtpSuite;
using ti::test::Harness;

constexpr const char* kRtpCaps =
    "application/x-rtp, media=(string)application, clock-rate=(int)90000, "
    "encoding-name=(string)X-TI-SKEL, payload=(int)96";
constexpr const char* kSrtpCaps =
    "application/x-srtp, media=(string)application, clock-rate=(int)90000, "
    "encoding-name=(string)X-TI-SKEL, payload=(int)96";
const std::string kSecret = "TISK skeleton key frame";  // in every payload

// A directory of the test's own for key files, removed after it.
class SrtpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("ti-srtp-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A key file with a fresh key for `suite`; `key` gets the key.
  std::string key_file(const std::string& name, MasterKey* key = nullptr,
                       SrtpSuite suite = SrtpSuite::aes_cm_128_hmac_sha1_80) {
    const MasterKey k = ti::secure::random_key(suite);
    const fs::path p = dir_ / name;
    fs::remove(p);
    ti::secure::write_key_file(p, k, suite);
    if (key)
      *key = k;
    return p.string();
  }
  fs::path dir_;
};

GstBuffer* rtp_packet(guint32 ssrc, guint16 seq) {
  const std::string payload = kSecret + " " + std::to_string(seq);
  GstBuffer* b = gst_rtp_buffer_new_allocate(guint(payload.size()), 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
  gst_rtp_buffer_set_payload_type(&rtp, 96);
  gst_rtp_buffer_set_ssrc(&rtp, ssrc);
  gst_rtp_buffer_set_seq(&rtp, seq);
  gst_rtp_buffer_set_timestamp(&rtp, 3000u * seq);
  std::copy(payload.begin(), payload.end(), static_cast<char*>(gst_rtp_buffer_get_payload(&rtp)));
  gst_rtp_buffer_unmap(&rtp);
  return b;
}

Bytes bytes_of(GstBuffer* b) {
  Bytes out(gst_buffer_get_size(b));
  gst_buffer_extract(b, 0, out.data(), out.size());
  return out;
}

bool contains(const Bytes& hay, const std::string& needle) {
  return std::search(hay.begin(), hay.end(), needle.begin(), needle.end()) != hay.end();
}

// A tisrtpenc or tisrtpdec with these properties ("name=value ..."), a bus to read its
// messages and a harness on its pads.
struct Element {
  Element(const char* factory, const std::string& properties)
      : element(make(factory, properties)), bus(element), harness(element, "sink", "src") {}
  static GstElement* make(const char* factory, const std::string& properties) {
    GstElement* e = gst_element_factory_make(factory, nullptr);
    gchar** pairs = g_strsplit(properties.c_str(), " ", -1);
    for (gchar** p = pairs; *p; ++p)
      if (gchar* eq = std::strchr(*p, '=')) {
        *eq = '\0';
        gst_util_set_object_arg(G_OBJECT(e), *p, eq + 1);
      }
    g_strfreev(pairs);
    return e;
  }
  ~Element() { gst_object_unref(element); }
  guint64 stat(const char* field) { return ti::test::stat_uint(element, field); }
  gboolean reload_key() {
    gboolean ok = FALSE;
    g_signal_emit_by_name(element, "reload-key", &ok);
    return ok;
  }
  GstElement* element;
  ti::test::ElementBus bus;
  Harness harness;
};

// An encoder and a decoder with these key files and extra properties.
struct Link {
  Link(const std::string& enc_key, const std::string& dec_key, const std::string& enc_props = "",
       const std::string& dec_props = "")
      : enc("tisrtpenc", "key-file=" + enc_key + " " + enc_props),
        dec("tisrtpdec", "key-file=" + dec_key + " " + dec_props) {
    enc.harness.set_src_caps(kRtpCaps);
    dec.harness.set_src_caps(kSrtpCaps);
  }
  // The packet protected by the encoder (transfer full).
  GstBuffer* protect(GstBuffer* clear) {
    EXPECT_EQ(enc.harness.push(clear), GST_FLOW_OK);
    return enc.harness.pull();
  }
  // The decoder's output for `secure` (taken), null when it dropped it.
  GstBuffer* receive(GstBuffer* secure) {
    EXPECT_EQ(dec.harness.push(secure), GST_FLOW_OK);
    return dec.harness.try_pull();
  }
  Element enc, dec;
};

TEST_F(SrtpTest, PacketsComeBackAsTheyWereSentAndAreEncryptedOnTheWay) {
  const std::string key = key_file("site.key");
  Link link(key, key);
  for (guint16 seq = 0; seq < 50; ++seq) {
    GstBuffer* clear = rtp_packet(1234, seq);
    const Bytes sent = bytes_of(clear);
    GstBuffer* wire = link.protect(clear);
    const Bytes on_wire = bytes_of(wire);
    EXPECT_EQ(on_wire.size(), sent.size() + 10);
    EXPECT_FALSE(contains(on_wire, kSecret));
    GstBuffer* back = link.receive(wire);
    ASSERT_NE(back, nullptr);
    EXPECT_EQ(bytes_of(back), sent);
    gst_buffer_unref(back);
  }
  GstCaps* caps = link.enc.harness.output_caps();
  EXPECT_STREQ(gst_structure_get_name(gst_caps_get_structure(caps, 0)), "application/x-srtp");
  gst_caps_unref(caps);
  caps = link.dec.harness.output_caps();
  EXPECT_TRUE(gst_caps_is_equal(caps, gst_caps_from_string(kRtpCaps)));
  gst_caps_unref(caps);
  EXPECT_EQ(link.enc.stat("rtp"), 50u);
  EXPECT_EQ(link.dec.stat("passed"), 50u);
  EXPECT_EQ(link.dec.stat("senders"), 1u);
}

TEST_F(SrtpTest, EverySuiteWorks) {
  for (const char* suite : {"aes-cm-128-hmac-sha1-80", "aes-256-cm-hmac-sha1-80",
                            "aead-aes-128-gcm", "aead-aes-256-gcm"}) {
    const std::string key =
        key_file(std::string(suite) + ".key", nullptr, *ti::secure::suite_from_name(suite));
    const std::string s = std::string("suite=") + suite;
    Link link(key, key, s, s);
    GstBuffer* back = link.receive(link.protect(rtp_packet(7, 1)));
    EXPECT_NE(back, nullptr) << suite;
    if (back)
      gst_buffer_unref(back);
  }
}

std::string hex(const Bytes& b) {
  std::string out;
  char two[3];
  for (std::uint8_t v : b) {
    std::snprintf(two, sizeof two, "%02x", v);
    out += two;
  }
  return out;
}

// GStreamer's srtpdec decodes what tisrtpenc sends, and tisrtpdec what srtpenc sends: both are
// standard SRTP.
TEST_F(SrtpTest, GStreamersOwnSrtpElementsInteroperate) {
  MasterKey key;
  const std::string file = key_file("site.key", &key);
  Harness enc("tisrtpenc key-file=" + file);
  enc.set_src_caps(kRtpCaps);
  GstElement* srtpdec = gst_element_factory_make("srtpdec", nullptr);
  ASSERT_NE(srtpdec, nullptr) << "srtpdec (gst-plugins-bad) is missing";
  ti::test::ElementBus dec_bus(srtpdec);
  Harness dec(srtpdec, "rtp_sink", "rtp_src");
  dec.set_src_caps("application/x-srtp, payload=(int)96, ssrc=(uint)4321, srtp-key=(buffer)" +
                   hex(key.bytes()) +
                   ", srtp-cipher=(string)aes-128-icm, srtp-auth=(string)hmac-sha1-80, "
                   "srtcp-cipher=(string)aes-128-icm, srtcp-auth=(string)hmac-sha1-80");
  for (guint16 seq = 100; seq < 110; ++seq) {
    GstBuffer* clear = rtp_packet(4321, seq);
    const Bytes sent = bytes_of(clear);
    ASSERT_EQ(enc.push(clear), GST_FLOW_OK);
    ASSERT_EQ(dec.push(enc.pull()), GST_FLOW_OK);
    GstBuffer* back = dec.try_pull();
    ASSERT_NE(back, nullptr) << "srtpdec refused packet " << seq;
    EXPECT_EQ(bytes_of(back), sent);
    gst_buffer_unref(back);
  }

  GstElement* srtpenc = gst_element_factory_make("srtpenc", nullptr);
  ASSERT_NE(srtpenc, nullptr);
  GstBuffer* key_buffer = gst_buffer_new_memdup(key.bytes().data(), key.bytes().size());
  g_object_set(srtpenc, "key", key_buffer, nullptr);
  gst_buffer_unref(key_buffer);
  ti::test::ElementBus enc_bus(srtpenc);
  Harness theirs(srtpenc, "rtp_sink_0", "rtp_src_0");
  theirs.set_src_caps(kRtpCaps);
  Harness ours("tisrtpdec key-file=" + file);
  ours.set_src_caps(kSrtpCaps);
  for (guint16 seq = 7; seq < 17; ++seq) {
    GstBuffer* clear = rtp_packet(999, seq);
    const Bytes sent = bytes_of(clear);
    ASSERT_EQ(theirs.push(clear), GST_FLOW_OK);
    ASSERT_EQ(ours.push(theirs.pull()), GST_FLOW_OK);
    GstBuffer* back = ours.try_pull();
    ASSERT_NE(back, nullptr) << "tisrtpdec refused srtpenc's packet " << seq;
    EXPECT_EQ(bytes_of(back), sent);
    gst_buffer_unref(back);
  }
}

TEST_F(SrtpTest, PacketsWithoutTheKeyAreDroppedAndCounted) {
  const std::string key = key_file("site.key");
  const std::string other = key_file("other.key");
  Link link(key, key);
  Link stranger(other, key);
  // A sender with the wrong key, under an SSRC of its own: 20 unknown-sender drops.
  for (guint16 seq = 0; seq < 20; ++seq)
    EXPECT_EQ(link.receive(stranger.protect(rtp_packet(555, seq))), nullptr);
  // Clear RTP, valid X-TI-SKEL-looking packets: unknown-sender too.
  for (guint16 seq = 0; seq < 5; ++seq)
    EXPECT_EQ(link.receive(rtp_packet(556, seq)), nullptr);
  // The real sender gets through; then the stranger under its SSRC is forged.
  GstBuffer* back = link.receive(link.protect(rtp_packet(1234, 0)));
  ASSERT_NE(back, nullptr);
  gst_buffer_unref(back);
  for (guint16 seq = 1; seq < 4; ++seq)
    EXPECT_EQ(link.receive(stranger.protect(rtp_packet(1234, seq))), nullptr);
  // One byte of a real packet altered: forged.
  GstBuffer* wire = link.protect(rtp_packet(1234, 4));
  GstMapInfo map;
  gst_buffer_map(wire, &map, GST_MAP_WRITE);
  map.data[20] ^= 0x40;
  gst_buffer_unmap(wire, &map);
  EXPECT_EQ(link.receive(wire), nullptr);
  EXPECT_EQ(link.dec.stat("unknown-sender"), 25u);
  EXPECT_EQ(link.dec.stat("forged"), 4u);
  EXPECT_EQ(link.dec.stat("passed"), 1u);
  EXPECT_EQ(link.dec.stat("packets"), 30u);
  // The warnings: one per kind a second at most, each with a count.
  const std::vector<std::string> warnings = link.dec.bus.warnings();
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("Dropped 1 SRTP packet(s) (unknown-sender)"), std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[1].find("(forged)"), std::string::npos) << warnings[1];
}

TEST_F(SrtpTest, ReplaysAreDroppedAndCounted) {
  const std::string key = key_file("site.key");
  Link link(key, key);
  std::vector<GstBuffer*> sent;
  for (guint16 seq = 0; seq < 10; ++seq) {
    GstBuffer* wire = link.protect(rtp_packet(1234, seq));
    sent.push_back(gst_buffer_copy(wire));
    GstBuffer* back = link.receive(wire);
    ASSERT_NE(back, nullptr);
    gst_buffer_unref(back);
  }
  for (GstBuffer* b : sent)
    EXPECT_EQ(link.receive(b), nullptr);  // each one again
  EXPECT_EQ(link.dec.stat("replayed"), 10u);
  EXPECT_EQ(link.dec.stat("passed"), 10u);
}

TEST_F(SrtpTest, AKeyFileThatIsNotSafeOrNotAKeyStopsTheElementWithTheReason) {
  const std::string open = key_file("open.key");
  ::chmod(open.c_str(), 0644);
  const std::string source = std::string("appsrc caps=\"") + kSrtpCaps + "\" ! ";
  EXPECT_NE(ti::test::pipeline_error(source + "tisrtpdec key-file=" + open + " ! fakesink")
                .find("open.key: the key file is open to others (mode 0644)"),
            std::string::npos);
  const fs::path wrong = dir_ / "wrong.key";
  std::ofstream(wrong) << "c2hvcnQga2V5\n";
  ::chmod(wrong.c_str(), 0600);
  EXPECT_NE(
      ti::test::pipeline_error(source + "tisrtpdec key-file=" + wrong.string() + " ! fakesink")
          .find("holds a key of 9 bytes; AES_CM_128_HMAC_SHA1_80 needs 30"),
      std::string::npos);
  EXPECT_NE(ti::test::pipeline_error(std::string("appsrc caps=\"") + kRtpCaps +
                                     "\" ! tisrtpenc ! fakesink")
                .find("No key-file"),
            std::string::npos);
  EXPECT_NE(ti::test::pipeline_error(source + "tisrtpdec key-file=" + (dir_ / "none.key").string() +
                                     " ! fakesink")
                .find("none.key: cannot open the key file: No such file or directory"),
            std::string::npos);
}

TEST_F(SrtpTest, ARolloverLosesNoPacket) {
  const std::string key = key_file("site.key");
  Link link(key, key, "rekey-delay=0", "key-grace=60000");
  guint16 seq = 0;
  int passed = 0;
  auto send = [&](int n) {
    for (int i = 0; i < n; ++i) {
      GstBuffer* back = link.receive(link.protect(rtp_packet(1234, seq++)));
      passed += back != nullptr;
      if (back)
        gst_buffer_unref(back);
    }
  };
  send(20);
  // The new key in the same file; the receiver reads it first, then the sender.
  const fs::path next = dir_ / "next.key";
  ti::secure::write_key_file(next, ti::secure::random_key(SrtpSuite::aes_cm_128_hmac_sha1_80),
                             SrtpSuite::aes_cm_128_hmac_sha1_80);
  fs::rename(next, key);
  EXPECT_TRUE(link.dec.reload_key());
  send(5);  // still under the old key
  // A packet sent under the old key that arrives after the first under the new one.
  GstBuffer* late = link.protect(rtp_packet(1234, seq++));
  EXPECT_TRUE(link.enc.reload_key());
  send(20);
  GstBuffer* back = link.receive(late);
  EXPECT_NE(back, nullptr);
  passed += back != nullptr;
  if (back)
    gst_buffer_unref(back);
  EXPECT_EQ(passed, 46);
  EXPECT_EQ(link.dec.stat("rollovers"), 1u);
  EXPECT_EQ(link.dec.stat("keys-accepted"), 2u);  // the old one kept for its grace
  EXPECT_EQ(link.enc.stat("rekeys"), 1u);
  EXPECT_EQ(link.dec.stat("packets"), 46u);
  // Reading the same key again changes nothing.
  EXPECT_TRUE(link.enc.reload_key());
  send(5);
  EXPECT_EQ(link.enc.stat("rekeys"), 1u);
  EXPECT_EQ(passed, 51);
}

TEST_F(SrtpTest, AKeyUsedBeforeIsRefusedAndTheStreamGoesOn) {
  const std::string key = key_file("site.key");
  const std::string first = fs::path(key).parent_path() / "first.key";
  fs::copy_file(key, first);
  Link link(key, key, "rekey-delay=0");
  auto passes = [&](guint16 seq) {
    GstBuffer* back = link.receive(link.protect(rtp_packet(1234, seq)));
    if (back)
      gst_buffer_unref(back);
    return back != nullptr;
  };
  EXPECT_TRUE(passes(1));
  ti::secure::write_key_file(dir_ / "next.key",
                             ti::secure::random_key(SrtpSuite::aes_cm_128_hmac_sha1_80),
                             SrtpSuite::aes_cm_128_hmac_sha1_80);
  fs::rename(dir_ / "next.key", key);
  EXPECT_TRUE(link.dec.reload_key());
  EXPECT_TRUE(link.enc.reload_key());
  EXPECT_TRUE(passes(2));
  EXPECT_EQ(link.enc.stat("rekeys"), 1u);
  // Back to the first key: refused by both, with a warning; the second key stays in use.
  fs::rename(first, key);
  EXPECT_FALSE(link.enc.reload_key());
  EXPECT_TRUE(link.dec.reload_key());  // read; refused when the next packet comes
  EXPECT_TRUE(passes(3));
  EXPECT_EQ(link.enc.stat("rekeys"), 1u);
  const std::vector<std::string> enc_warnings = link.enc.bus.warnings();
  ASSERT_EQ(enc_warnings.size(), 1u);
  EXPECT_NE(enc_warnings[0].find("holds a key sent with before; a key is used once"),
            std::string::npos)
      << enc_warnings[0];
  const std::vector<std::string> dec_warnings = link.dec.bus.warnings();
  ASSERT_EQ(dec_warnings.size(), 1u);
  EXPECT_NE(dec_warnings[0].find("a key accepted before and since replaced"), std::string::npos)
      << dec_warnings[0];
}

TEST_F(SrtpTest, ABadKeyFileOnReloadKeepsTheKeyInUse) {
  const std::string key = key_file("site.key");
  Link link(key, key, "rekey-delay=0");
  GstBuffer* back = link.receive(link.protect(rtp_packet(1, 1)));
  ASSERT_NE(back, nullptr);
  gst_buffer_unref(back);
  ::chmod(key.c_str(), 0644);
  EXPECT_FALSE(link.enc.reload_key());
  const std::vector<std::string> warnings = link.enc.bus.warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("open to others (mode 0644); only its owner may read it: chmod 600"),
            std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("the key in use stays"), std::string::npos);
  back = link.receive(link.protect(rtp_packet(1, 2)));
  EXPECT_NE(back, nullptr);
  if (back)
    gst_buffer_unref(back);
}

}  // namespace
