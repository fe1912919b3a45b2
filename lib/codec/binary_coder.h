// An adaptive binary arithmetic coder, for the delta frames' poses (docs/bitstream.md, "Pose
// coding"): integer arithmetic only, so that any two implementations of the specification
// produce and read the same bits.
//
// The coder is the classic one of Witten, Neal and Cleary with 32-bit bounds: each bit narrows
// [low, high] in proportion to the probability of a 0, and the bounds are doubled out bit by bit
// (a bit straddling the middle is held back until it is known). A probability is 16 bits (the
// chance of a 0 times 65536) and follows the bits it codes (AdaptiveBit). The encoder's last bits
// are what makes the value fall inside the final interval; the decoder reads zeros beyond the
// end, so the encoder leaves trailing zero bytes out: a frame pays for no padding.
//
// Integers (SignedContext) are binarised as a zero flag, a sign and an Exp-Golomb magnitude whose
// prefix bits and first suffix bit have contexts of their own; the other suffix bits are coded at
// one half.
//
// Thread-safety: value types; one object per thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace ti::codec {

// The probability that the next bit is 0, in 1/65536, adapting by 1/16 of the distance to the
// bit it saw: it stays within 15 .. 65521.
struct AdaptiveBit {
  std::uint16_t p0 = 32768;
  void update(int bit) {
    if (bit)
      p0 = std::uint16_t(p0 - (p0 >> 4));
    else
      p0 = std::uint16_t(p0 + ((65536u - p0) >> 4));
  }
};

class BinaryEncoder {
 public:
  // Appends to `out`.
  explicit BinaryEncoder(std::vector<std::uint8_t>& out) : out_(out), start_(out.size()) {}
  void encode(int bit, AdaptiveBit& context);
  void encode_equiprobable(int bit);
  // The last bits; trailing zero bytes are left out. Call once.
  void finish();

 private:
  void encode_with(int bit, std::uint32_t p0);
  void put_bit(int bit);
  std::vector<std::uint8_t>& out_;
  std::size_t start_;
  std::uint64_t low_ = 0, high_ = 0xffffffffu;
  int pending_ = 0;
  std::uint8_t byte_ = 0;
  int bits_ = 0;
};

class BinaryDecoder {
 public:
  // Reads `data` and zeros beyond it.
  explicit BinaryDecoder(std::span<const std::uint8_t> data);
  int decode(AdaptiveBit& context);
  int decode_equiprobable();

 private:
  int decode_with(std::uint32_t p0);
  int next_bit();
  std::span<const std::uint8_t> data_;
  std::size_t position_ = 0;  // bits read
  std::uint64_t low_ = 0, high_ = 0xffffffffu, value_ = 0;
};

// The contexts of one kind of signed integer.
struct SignedContext {
  static constexpr int kMaxClass = 31;  // magnitudes below 2^31
  AdaptiveBit zero, sign;
  std::array<AdaptiveBit, kMaxClass + 1> prefix{};
  std::array<AdaptiveBit, kMaxClass + 1> suffix{};
};

// Any v but INT32_MIN.
void encode_signed(BinaryEncoder& e, std::int32_t v, SignedContext& c);
// Returns false for a prefix longer than kMaxClass (corrupt data).
bool decode_signed(BinaryDecoder& d, std::int32_t& v, SignedContext& c);

}  // namespace ti::codec
