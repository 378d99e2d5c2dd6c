// libFuzzer target: the map loader (map/map_io.h). Mutated bytes almost never keep their CRCs,
// so before loading, the header's rig fingerprint and CRC and every section's CRC are re-signed
// (as a hostile user can): the fuzzer then reaches the decoding and value checks, not just the
// checksum test. Layout: docs/map_format.md.
#include <cstring>
#include <vector>

#include "common/error.h"
#include "fuzz/fuzz_quiet_log.h"
#include "fuzz/fuzz_input_file.h"
#include "fuzz/fuzz_rig.h"
#include "map/binary_stream.h"
#include "map/map_io.h"
#include "map/rig_fingerprint.h"

namespace {

constexpr std::size_t kHeaderBytes = 52;         // the header CRC is its last 4 bytes
constexpr std::size_t kFingerprintOffset = 16;   // after magic (8), version (4), flags (4)
constexpr std::size_t kSectionHeaderBytes = 16;  // tag, u64 length, u32 CRC

void resign(std::vector<uint8_t>& bytes, uint64_t fingerprint) {
  if (bytes.size() < kHeaderBytes) return;
  std::memcpy(bytes.data() + kFingerprintOffset, &fingerprint, 8);
  const uint32_t header_crc = geoflow::crc32(bytes.data(), kHeaderBytes - 4);
  std::memcpy(bytes.data() + kHeaderBytes - 4, &header_crc, 4);
  std::size_t pos = kHeaderBytes;
  while (bytes.size() - pos >= kSectionHeaderBytes) {
    uint64_t length = 0;
    std::memcpy(&length, bytes.data() + pos + 4, 8);
    const std::size_t body = pos + kSectionHeaderBytes;
    if (length > bytes.size() - body) return;
    const uint32_t crc = geoflow::crc32(bytes.data() + body, static_cast<std::size_t>(length));
    std::memcpy(bytes.data() + pos + 12, &crc, 4);
    pos = body + static_cast<std::size_t>(length);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const geoflow::Rig rig = geoflow::fuzz::fuzz_rig();
  static const uint64_t fingerprint = geoflow::rig_fingerprint(rig);
  std::vector<uint8_t> bytes(data, data + size);
  resign(bytes, fingerprint);
  const std::string path = geoflow::fuzz::write_input_file(bytes.data(), bytes.size(), ".map");
  try {
    geoflow::load_map(path, rig);
  } catch (const geoflow::Error&) {
  }
  return 0;
}
