#include "map/binary_stream.h"

#include <array>

#include "common/error.h"

namespace geoflow {
namespace {

std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> table{};
  for (uint32_t n = 0; n < 256; ++n) {
    uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  return table;
}

}  // namespace

uint32_t crc32(const uint8_t* data, std::size_t size, uint32_t crc) {
  static const std::array<uint32_t, 256> table = make_crc_table();  // immutable after init
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

void ByteWriter::bytes(const void* data, std::size_t size) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  buffer_.insert(buffer_.end(), p, p + size);
}

void ByteWriter::string(const std::string& s) {
  u32(static_cast<uint32_t>(s.size()));
  bytes(s.data(), s.size());
}

void ByteWriter::patch_u32(std::size_t offset, uint32_t v) {
  for (int i = 0; i < 4; ++i) buffer_.at(offset + static_cast<std::size_t>(i)) = static_cast<uint8_t>(v >> (8 * i));
}

void ByteWriter::patch_u64(std::size_t offset, uint64_t v) {
  for (int i = 0; i < 8; ++i) buffer_.at(offset + static_cast<std::size_t>(i)) = static_cast<uint8_t>(v >> (8 * i));
}

bool ByteReader::flag() {
  const uint8_t v = u8();
  if (v > 1) fail("a flag byte is " + std::to_string(v) + ", expected 0 or 1");
  return v == 1;
}

void ByteReader::bytes(void* out, std::size_t size) {
  if (remaining() < size) short_read(size);
  if (size > 0) std::memcpy(out, data_ + pos_, size);
  pos_ += size;
}

std::string ByteReader::string(std::size_t max_size) {
  const std::size_t n = u32();
  if (n > max_size) fail("a string of " + std::to_string(n) + " bytes is longer than allowed");
  if (remaining() < n) short_read(n);
  std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
  pos_ += n;
  return s;
}

std::size_t ByteReader::count(std::size_t min_element_bytes, const char* what) {
  const std::size_t n = u32();
  if (min_element_bytes > 0 && n > remaining() / min_element_bytes) {
    fail(std::string("the count of ") + what + " (" + std::to_string(n) +
         ") needs more bytes than the " + std::to_string(remaining()) + " left");
  }
  return n;
}

void ByteReader::skip(std::size_t n) {
  if (remaining() < n) short_read(n);
  pos_ += n;
}

void ByteReader::fail(const std::string& message) const {
  throw InputError(file_, context_ + ": " + message + " (at byte " +
                              std::to_string(file_offset()) + ")");
}

void ByteReader::short_read(std::size_t wanted) const {
  fail("the file is truncated: " + std::to_string(wanted) + " more bytes needed, " +
       std::to_string(remaining()) + " left");
}

}  // namespace geoflow
