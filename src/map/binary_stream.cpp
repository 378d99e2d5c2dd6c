#include "map/binary_stream.h"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/error.h"

namespace geoflow {
namespace {

// Slicing-by-8 tables: table[0] is the byte-at-a-time table, table[k][n] the CRC of byte n
// followed by k zero bytes, so eight bytes are folded in per step (map files are large).
using CrcTables = std::array<std::array<uint32_t, 256>, 8>;

CrcTables make_crc_tables() {
  CrcTables t{};
  for (uint32_t n = 0; n < 256; ++n) {
    uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][n] = c;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (uint32_t n = 0; n < 256; ++n) t[k][n] = (t[k - 1][n] >> 8) ^ t[0][t[k - 1][n] & 0xFFu];
  }
  return t;
}

uint32_t load_le32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

}  // namespace

uint32_t crc32(const uint8_t* data, std::size_t size, uint32_t crc) {
  static const CrcTables t = make_crc_tables();  // immutable after initialisation
  crc = ~crc;
  for (; size >= 8; size -= 8, data += 8) {
    const uint32_t lo = load_le32(data) ^ crc;
    const uint32_t hi = load_le32(data + 4);
    crc = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
          t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
  }
  for (; size > 0; --size, ++data) crc = t[0][(crc ^ *data) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

ByteWriter::ByteWriter(int fd, std::string name, std::size_t chunk)
    : fd_(fd), name_(std::move(name)), chunk_(std::max<std::size_t>(chunk, 64)) {
  grow(chunk_ + 64);
}

void ByteWriter::grow(std::size_t capacity) {
  capacity = std::max(capacity, 2 * capacity_);
  std::unique_ptr<uint8_t[]> bigger(new uint8_t[capacity]);
  if (size_ > 0) std::memcpy(bigger.get(), data_.get(), size_);
  data_ = std::move(bigger);
  capacity_ = capacity;
}

void ByteWriter::string(const std::string& s) {
  u32(static_cast<uint32_t>(s.size()));
  bytes(s.data(), s.size());
}

void ByteWriter::flush() {
  if (fd_ < 0 || size_ == 0) return;
  if (crc_active_) {
    const std::size_t from = crc_start_ > flushed_ ? crc_start_ - flushed_ : 0;
    crc_ = crc32(data_.get() + from, size_ - from, crc_);
  }
  write_all(fd_, data_.get(), size_, name_);
  flushed_ += size_;
  size_ = 0;
}

void ByteWriter::begin_crc() {
  crc_active_ = true;
  crc_start_ = size();
  crc_ = 0;
}

uint32_t ByteWriter::end_crc() {
  const std::size_t from = crc_start_ > flushed_ ? crc_start_ - flushed_ : 0;
  crc_ = crc32(data_.get() + from, size_ - from, crc_);
  crc_active_ = false;
  return crc_;
}

void ByteWriter::patch(std::size_t offset, const uint8_t* bytes, std::size_t n) {
  if (offset + n > size()) throw std::out_of_range("ByteWriter::patch past the end");
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t at = offset + i;
    if (at >= flushed_) {
      data_[at - flushed_] = bytes[i];
    } else if (::pwrite(fd_, bytes + i, 1, static_cast<off_t>(at)) != 1) {
      throw Error("cannot write " + name_ + ": " + std::strerror(errno));
    }
  }
}

void ByteWriter::patch_u32(std::size_t offset, uint32_t v) {
  uint8_t b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<uint8_t>(v >> (8 * i));
  patch(offset, b, 4);
}

void ByteWriter::patch_u64(std::size_t offset, uint64_t v) {
  uint8_t b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<uint8_t>(v >> (8 * i));
  patch(offset, b, 8);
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
