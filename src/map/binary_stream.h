// Little-endian byte encoding for the map file: an appending writer, a bounds-checked reader that
// reports every short or bad read as an InputError naming the file and byte offset, and CRC-32.
#pragma once

#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace geoflow {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib's crc32 and PNG), continuing
// from `crc`. Hand-written (slicing-by-8 tables, a few lines) so the map module need not link
// zlib for it.
uint32_t crc32(const uint8_t* data, std::size_t size, uint32_t crc = 0);

// Appends little-endian values to a byte buffer, kept in memory or streamed to a file
// descriptor in chunks (a large map is never held whole: first-touching a buffer of the file's
// size costs more than encoding it). An append is a capacity check and a memcpy.
class ByteWriter {
 public:
  ByteWriter() = default;  // everything stays in memory (data())
  // Streams to the open file descriptor `fd` (not closed here) whenever about `chunk` bytes are
  // buffered; `name` is the file's name for error messages. Write failures throw Error.
  ByteWriter(int fd, std::string name, std::size_t chunk = std::size_t{1} << 20);
  ByteWriter(const ByteWriter&) = delete;
  ByteWriter& operator=(const ByteWriter&) = delete;

  void u8(uint8_t v) { put_le(v, 1); }
  void u32(uint32_t v) { put_le(v, 4); }
  void u64(uint64_t v) { put_le(v, 8); }
  void i32(int32_t v) { put_le(static_cast<uint32_t>(v), 4); }
  void i64(int64_t v) { put_le(static_cast<uint64_t>(v), 8); }
  void f32(float v) {
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    put_le(bits, 4);
  }
  void f64(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    put_le(bits, 8);
  }
  void bytes(const void* data, std::size_t size) {
    reserve_more(size);
    if (size > 0) std::memcpy(data_.get() + size_, data, size);
    size_ += size;
    if (size_ >= chunk_) flush();
  }
  // u32 length, then the bytes.
  void string(const std::string& s);
  // Overwrites 4 or 8 bytes at stream offset `offset` (for lengths and checksums known only
  // later), in the buffer or, when already streamed, in the file.
  void patch_u32(std::size_t offset, uint32_t v);
  void patch_u64(std::size_t offset, uint64_t v);
  // CRC-32 of the bytes appended between begin_crc() and end_crc() (one at a time).
  void begin_crc();
  uint32_t end_crc();
  // Writes the buffered bytes to the file (nothing in memory mode).
  void flush();

  std::size_t size() const { return flushed_ + size_; }  // bytes appended so far
  const uint8_t* data() const { return data_.get(); }    // memory mode: all of them

 private:
  void reserve_more(std::size_t n) {
    if (capacity_ - size_ < n) grow(size_ + n);
  }
  void grow(std::size_t capacity);
  void patch(std::size_t offset, const uint8_t* bytes, std::size_t n);
  void put_le(uint64_t v, int n) {
    reserve_more(static_cast<std::size_t>(n));
    uint8_t* out = data_.get() + size_;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    std::memcpy(out, &v, static_cast<std::size_t>(n));  // low bytes first
#else
    for (int i = 0; i < n; ++i) out[i] = static_cast<uint8_t>(v >> (8 * i));
#endif
    size_ += static_cast<std::size_t>(n);
    if (size_ >= chunk_) flush();
  }

  std::unique_ptr<uint8_t[]> data_;
  std::size_t size_ = 0;      // bytes in data_
  std::size_t capacity_ = 0;
  std::size_t flushed_ = 0;   // bytes already written to the file
  int fd_ = -1;
  std::string name_;
  std::size_t chunk_ = static_cast<std::size_t>(-1);
  bool crc_active_ = false;
  std::size_t crc_start_ = 0;  // stream offset where the running CRC starts
  uint32_t crc_ = 0;
};

// Reads little-endian values from [data, data + size). `base_offset` is the position of data[0]
// in the file, so errors give file offsets. Every read checks the bytes remaining first.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, std::size_t size, std::string file, std::string context,
             std::size_t base_offset = 0)
      : data_(data), size_(size), file_(std::move(file)), context_(std::move(context)),
        base_(base_offset) {}

  uint8_t u8() { return static_cast<uint8_t>(get_le(1)); }
  uint32_t u32() { return static_cast<uint32_t>(get_le(4)); }
  uint64_t u64() { return get_le(8); }
  int32_t i32() { return static_cast<int32_t>(static_cast<uint32_t>(get_le(4))); }
  int64_t i64() { return static_cast<int64_t>(get_le(8)); }
  float f32() {
    const uint32_t bits = static_cast<uint32_t>(get_le(4));
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  double f64() {
    const uint64_t bits = get_le(8);
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  bool flag();  // one byte, 0 or 1 (anything else is an error)
  void bytes(void* out, std::size_t size);
  std::string string(std::size_t max_size = 1u << 20);
  // A u32 element count, refused when count * min_element_bytes exceeds the bytes left (so a
  // corrupt count can never make the caller allocate more than the file holds).
  std::size_t count(std::size_t min_element_bytes, const char* what);

  std::size_t remaining() const { return size_ - pos_; }
  std::size_t position() const { return pos_; }        // within this reader
  std::size_t file_offset() const { return base_ + pos_; }
  const uint8_t* current() const { return data_ + pos_; }
  void skip(std::size_t n);
  void set_context(std::string context) { context_ = std::move(context); }
  const std::string& file() const { return file_; }

  // Throws InputError(file, "<context>: <message> (at byte N)").
  [[noreturn]] void fail(const std::string& message) const;

 private:
  uint64_t get_le(int n) {
    if (remaining() < static_cast<std::size_t>(n)) short_read(static_cast<std::size_t>(n));
    uint64_t v = 0;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    std::memcpy(&v, data_ + pos_, static_cast<std::size_t>(n));
#else
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(data_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
#endif
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  [[noreturn]] void short_read(std::size_t wanted) const;

  const uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::string file_;
  std::string context_;
  std::size_t base_;
};

}  // namespace geoflow
