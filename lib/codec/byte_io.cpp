#include "byte_io.h"

#include <cstring>

#include "core/error.h"

namespace ti::codec {

void ByteWriter::u16(std::uint16_t v) {
  out_.push_back(std::uint8_t(v));
  out_.push_back(std::uint8_t(v >> 8));
}

void ByteWriter::u32(std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    out_.push_back(std::uint8_t(v >> (8 * i)));
}

void ByteWriter::f32(float v) {
  std::uint32_t bits;
  std::memcpy(&bits, &v, 4);
  u32(bits);
}

void ByteWriter::varint(std::uint32_t v) {
  while (v >= 0x80) {
    out_.push_back(std::uint8_t(v | 0x80));
    v >>= 7;
  }
  out_.push_back(std::uint8_t(v));
}

void ByteWriter::block(std::span<const std::uint8_t> b) {
  u32(std::uint32_t(b.size()));
  bytes(b);
}

void ByteWriter::patch_u32(std::size_t offset, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    out_.at(offset + std::size_t(i)) = std::uint8_t(v >> (8 * i));
}

void ByteReader::fail(const std::string& message) const {
  throw core::Error(what_ + ": " + message);
}

std::span<const std::uint8_t> ByteReader::take(std::size_t n, const char* field) {
  if (n > remaining())
    fail(std::string("truncated (") + field + ": " + std::to_string(n) + " bytes needed, " +
         std::to_string(remaining()) + " left)");
  const auto s = data_.subspan(pos_, n);
  pos_ += n;
  return s;
}

std::uint8_t ByteReader::u8(const char* field) {
  return take(1, field)[0];
}

std::uint16_t ByteReader::u16(const char* field) {
  const auto b = take(2, field);
  return std::uint16_t(b[0] | (b[1] << 8));
}

std::uint32_t ByteReader::u32(const char* field) {
  const auto b = take(4, field);
  return std::uint32_t(b[0]) | (std::uint32_t(b[1]) << 8) | (std::uint32_t(b[2]) << 16) |
         (std::uint32_t(b[3]) << 24);
}

float ByteReader::f32(const char* field) {
  const std::uint32_t bits = u32(field);
  float v;
  std::memcpy(&v, &bits, 4);
  return v;
}

std::uint32_t ByteReader::varint(const char* field) {
  std::uint32_t v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    const std::uint8_t b = u8(field);
    if (shift == 28 && (b & 0xf0))
      fail(std::string("varint too long (") + field + ")");
    v |= std::uint32_t(b & 0x7f) << shift;
    if (!(b & 0x80))
      return v;
  }
  fail(std::string("varint too long (") + field + ")");
}

std::span<const std::uint8_t> ByteReader::bytes(std::size_t n, const char* field) {
  return take(n, field);
}

std::span<const std::uint8_t> ByteReader::block(const char* field) {
  const std::uint32_t n = u32(field);
  return take(n, field);
}

}  // namespace ti::codec
