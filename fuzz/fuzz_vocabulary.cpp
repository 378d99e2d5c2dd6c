// libFuzzer target: the vocabulary loader (features/orb/vocabulary_io.h), text or binary as
// load_vocabulary detects. A binary input (magic GFVOCAB\0) gets its trailing checksum re-signed
// first so the fuzzer reaches the node and tree checks.
#include <cstring>
#include <vector>

#include "common/error.h"
#include "fuzz/fuzz_quiet_log.h"
#include "features/orb/vocabulary_io.h"
#include "fuzz/fuzz_input_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  constexpr char kMagic[8] = {'G', 'F', 'V', 'O', 'C', 'A', 'B', '\0'};
  if (bytes.size() >= 48 && std::memcmp(bytes.data(), kMagic, 8) == 0) {
    const uint64_t sum =
        geoflow::vocabulary_checksum(reinterpret_cast<const char*>(bytes.data()), bytes.size() - 8);
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  const std::string path = geoflow::fuzz::write_input_file(bytes.data(), bytes.size(), "-vocabulary");
  try {
    geoflow::load_vocabulary(path);
  } catch (const geoflow::Error&) {
  }
  return 0;
}
