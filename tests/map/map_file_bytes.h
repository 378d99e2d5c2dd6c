// Byte-level access to map files for the map tests: read and write a file's bytes, the
// little-endian fields, the sections as docs/map_format.md lays them out, re-sealing a section or
// the header after a test edited it on purpose, and a file as an older format version wrote it.
#pragma once

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "map/binary_stream.h"

namespace geoflow {
namespace test {

inline std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

inline void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  // Removed and created rather than truncated: ext4 flushes a file truncated and rewritten
  // to disk on close, which made the truncation loops take seconds.
  std::remove(path.c_str());
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline uint32_t get_u32(const std::vector<uint8_t>& b, std::size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
  return v;
}
inline uint64_t get_u64(const std::vector<uint8_t>& b, std::size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(b[at + static_cast<std::size_t>(i)]) << (8 * i);
  return v;
}
inline void put_u32(std::vector<uint8_t>& b, std::size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<uint8_t>(v >> (8 * i));
}
inline void put_u64(std::vector<uint8_t>& b, std::size_t at, uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<uint8_t>(v >> (8 * i));
}

// Header: magic 8, version 4, flags 4, fingerprint 8, cameras 4, sections 4, counts 16, CRC 4.
constexpr std::size_t kVersionAt = 8, kSectionsAt = 28, kHeaderCrcAt = 48, kHeaderBytes = 52;
inline void resign_header(std::vector<uint8_t>& b) { put_u32(b, kHeaderCrcAt, crc32(b.data(), kHeaderCrcAt)); }

// Sections: tag, u64 length, u32 CRC, payload.
struct SectionSpan {
  std::string tag;
  std::size_t header = 0, payload = 0, length = 0;
};
inline std::vector<SectionSpan> sections_of(const std::vector<uint8_t>& b) {
  std::vector<SectionSpan> out;
  std::size_t at = kHeaderBytes;
  while (at + 16 <= b.size()) {
    SectionSpan s;
    s.tag.assign(reinterpret_cast<const char*>(&b[at]), 4);
    s.header = at;
    s.payload = at + 16;
    s.length = static_cast<std::size_t>(get_u64(b, at + 4));
    out.push_back(s);
    at = s.payload + s.length;
  }
  return out;
}

// Recomputes a section's CRC after the test edited its payload on purpose.
inline void reseal(std::vector<uint8_t>& b, const SectionSpan& s) {
  put_u32(b, s.header + 12, crc32(b.data() + s.payload, s.length));
}

// A file of this build as format version 1 or 2 wrote it: the metadata section without the
// inertial flag (version 3), the version field set, both re-sealed. Other sections stay.
inline std::vector<uint8_t> as_older_version(std::vector<uint8_t> b, uint32_t version) {
  const SectionSpan meta = sections_of(b).front();  // META: two i64 ids, then the u8 flag
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(meta.payload + 16));
  put_u64(b, meta.header + 4, 16);
  SectionSpan shorter = meta;
  shorter.length = 16;
  reseal(b, shorter);
  put_u32(b, kVersionAt, version);
  resign_header(b);
  return b;
}

}  // namespace test
}  // namespace geoflow
