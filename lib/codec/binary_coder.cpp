#include "binary_coder.h"

#include <cstdlib>

namespace ti::codec {
namespace {

constexpr std::uint64_t kHalf = 0x80000000u, kQuarter = 0x40000000u, kThreeQuarters = 0xc0000000u;

// Where [low, high] splits: a 0 takes low .. split, a 1 split + 1 .. high. The bounds always
// span more than a quarter, so both parts are non-empty for p0 in 15 .. 65521.
std::uint64_t split_of(std::uint64_t low, std::uint64_t high, std::uint32_t p0) {
  return low + (((high - low + 1) * p0) >> 16) - 1;
}

}  // namespace

void BinaryEncoder::put_bit(int bit) {
  byte_ = std::uint8_t(byte_ | (bit << (7 - bits_)));
  if (++bits_ == 8) {
    out_.push_back(byte_);
    byte_ = 0;
    bits_ = 0;
  }
}

void BinaryEncoder::encode_with(int bit, std::uint32_t p0) {
  const std::uint64_t split = split_of(low_, high_, p0);
  if (bit)
    low_ = split + 1;
  else
    high_ = split;
  for (;;) {
    int out = -1;
    if (high_ < kHalf) {
      out = 0;
    } else if (low_ >= kHalf) {
      out = 1;
      low_ -= kHalf;
      high_ -= kHalf;
    } else if (low_ >= kQuarter && high_ < kThreeQuarters) {
      ++pending_;
      low_ -= kQuarter;
      high_ -= kQuarter;
    } else {
      break;
    }
    if (out >= 0) {
      put_bit(out);
      for (; pending_ > 0; --pending_)
        put_bit(!out);
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
  }
}

void BinaryEncoder::encode(int bit, AdaptiveBit& context) {
  encode_with(bit, context.p0);
  context.update(bit);
}

void BinaryEncoder::encode_equiprobable(int bit) {
  encode_with(bit, 32768);
}

void BinaryEncoder::finish() {
  // A value in the final interval followed by zeros: a quarter or a half.
  const int out = low_ < kQuarter ? 0 : 1;
  put_bit(out);
  for (++pending_; pending_ > 0; --pending_)
    put_bit(!out);
  if (bits_ > 0) {
    out_.push_back(byte_);
    bits_ = 0;
  }
  while (out_.size() > start_ && out_.back() == 0)
    out_.pop_back();
}

BinaryDecoder::BinaryDecoder(std::span<const std::uint8_t> data) : data_(data) {
  for (int k = 0; k < 32; ++k)
    value_ = 2 * value_ + std::uint64_t(next_bit());
}

int BinaryDecoder::next_bit() {
  const std::size_t byte = position_ / 8;
  const int bit = byte < data_.size() ? (data_[byte] >> (7 - position_ % 8)) & 1 : 0;
  ++position_;
  return bit;
}

int BinaryDecoder::decode_with(std::uint32_t p0) {
  const std::uint64_t split = split_of(low_, high_, p0);
  const int bit = value_ > split;
  if (bit)
    low_ = split + 1;
  else
    high_ = split;
  for (;;) {
    if (high_ < kHalf) {
    } else if (low_ >= kHalf) {
      low_ -= kHalf;
      high_ -= kHalf;
      value_ -= kHalf;
    } else if (low_ >= kQuarter && high_ < kThreeQuarters) {
      low_ -= kQuarter;
      high_ -= kQuarter;
      value_ -= kQuarter;
    } else {
      break;
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
    value_ = 2 * value_ + std::uint64_t(next_bit());
  }
  return bit;
}

int BinaryDecoder::decode(AdaptiveBit& context) {
  const int bit = decode_with(context.p0);
  context.update(bit);
  return bit;
}

int BinaryDecoder::decode_equiprobable() {
  return decode_with(32768);
}

void encode_signed(BinaryEncoder& e, std::int32_t v, SignedContext& c) {
  e.encode(v != 0, c.zero);
  if (v == 0)
    return;
  e.encode(v < 0, c.sign);
  const std::uint32_t m = v < 0 ? std::uint32_t(-std::int64_t(v)) : std::uint32_t(v);
  int k = 0;
  while ((m >> (k + 1)) != 0)
    ++k;
  for (int i = 0; i < k; ++i)
    e.encode(1, c.prefix[std::size_t(i)]);
  e.encode(0, c.prefix[std::size_t(k)]);
  for (int b = k - 1; b >= 0; --b) {
    const int bit = int((m >> b) & 1);
    if (b == k - 1)
      e.encode(bit, c.suffix[std::size_t(k)]);
    else
      e.encode_equiprobable(bit);
  }
}

bool decode_signed(BinaryDecoder& d, std::int32_t& v, SignedContext& c) {
  if (!d.decode(c.zero)) {
    v = 0;
    return true;
  }
  const bool negative = d.decode(c.sign);
  int k = 0;
  while (d.decode(c.prefix[std::size_t(k)]))
    if (++k == SignedContext::kMaxClass)
      return false;
  std::uint32_t m = 1;
  for (int b = k - 1; b >= 0; --b)
    m = 2 * m +
        std::uint32_t(b == k - 1 ? d.decode(c.suffix[std::size_t(k)]) : d.decode_equiprobable());
  v = negative ? -std::int32_t(m) : std::int32_t(m);
  return true;
}

}  // namespace ti::codec
