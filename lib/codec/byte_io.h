// Little-endian byte writing and bounds-checked reading, for the bitstreams of lib/codec.
//
// ByteWriter appends to a std::vector. ByteReader reads from a span and throws core::Error
// "<what>: truncated (<field>)" when a field runs past the end, so a parser built on it never
// reads out of bounds whatever the bytes are. Varints are LEB128 (7 bits per byte, low first, at
// most 5 bytes for 32 bits); signed values go through zigzag (0, -1, 1, -2 ... -> 0, 1, 2, 3 ...).
//
// Thread-safety: value types; one object per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ti::codec {

inline std::uint32_t zigzag(std::int32_t v) {
  return (std::uint32_t(v) << 1) ^ std::uint32_t(v >> 31);
}
inline std::int32_t unzigzag(std::uint32_t v) {
  return std::int32_t(v >> 1) ^ -std::int32_t(v & 1);
}

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v);
  void u32(std::uint32_t v);
  void i32(std::int32_t v) { u32(std::uint32_t(v)); }
  void i16(std::int16_t v) { u16(std::uint16_t(v)); }
  void f32(float v);
  void varint(std::uint32_t v);
  void svarint(std::int32_t v) { varint(zigzag(v)); }
  void bytes(std::span<const std::uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  // A u32 length followed by the bytes.
  void block(std::span<const std::uint8_t> b);
  // Overwrites 4 bytes at `offset` (a size written after the fact).
  void patch_u32(std::size_t offset, std::uint32_t v);

  std::size_t size() const { return out_.size(); }

 private:
  std::vector<std::uint8_t>& out_;
};

class ByteReader {
 public:
  // `what` names the data in error messages ("tiskel frame").
  ByteReader(std::span<const std::uint8_t> data, std::string_view what)
      : data_(data), what_(what) {}

  std::uint8_t u8(const char* field);
  std::uint16_t u16(const char* field);
  std::uint32_t u32(const char* field);
  std::int32_t i32(const char* field) { return std::int32_t(u32(field)); }
  std::int16_t i16(const char* field) { return std::int16_t(u16(field)); }
  float f32(const char* field);
  std::uint32_t varint(const char* field);
  std::int32_t svarint(const char* field) { return unzigzag(varint(field)); }
  std::span<const std::uint8_t> bytes(std::size_t n, const char* field);
  // A u32 length and that many bytes.
  std::span<const std::uint8_t> block(const char* field);

  std::size_t position() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  // Throws core::Error "<what>: <message>".
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::span<const std::uint8_t> take(std::size_t n, const char* field);

  std::span<const std::uint8_t> data_;
  std::string what_;
  std::size_t pos_ = 0;
};

}  // namespace ti::codec
