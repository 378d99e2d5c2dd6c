// Writes the binary seeds of the map and vocabulary fuzz targets (fuzz/corpus/map, .../vocabulary)
// from small objects built here, so the committed seeds can be regenerated after a format change:
//   build-asan/fuzz/fuzz_write_seeds fuzz/corpus
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "features/orb/vocabulary_io.h"
#include "fuzz/fuzz_rig.h"
#include "map/map_io.h"
#include "tests/map/small_valid_map.h"

namespace {

using namespace geoflow;

// k = 2, L = 2: two inner nodes with two leaves each (ORBvoc.txt layout, docs/vocabulary.md).
std::string small_vocabulary_text() {
  std::string text = "2 2 0 0\n";
  const char* nodes[] = {"0 0", "0 0", "1 1", "1 1", "2 1", "2 1"};
  for (int n = 0; n < 6; ++n) {
    text += nodes[n];
    for (int b = 0; b < 32; ++b) text += " " + std::to_string((n * 37 + b * 11) % 256);
    text += n < 2 ? " 0\n" : " 0.5\n";
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " CORPUS_DIR\n";
    return 1;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir / "map");
  std::filesystem::create_directories(dir / "vocabulary");
  const Rig rig = fuzz::fuzz_rig();
  save_map((dir / "map" / "two_keyframes.map").string(), *test::small_valid_map(rig), rig);
  Map empty;
  empty.set_rig(std::make_shared<const Rig>(rig));
  save_map((dir / "map" / "empty.map").string(), empty, rig);
  const std::string text = small_vocabulary_text();
  std::ofstream((dir / "vocabulary" / "small.txt").string(), std::ios::binary) << text;
  const Vocabulary vocabulary = parse_vocabulary_text(text, "small.txt");
  std::ofstream((dir / "vocabulary" / "small.bin").string(), std::ios::binary) << vocabulary_to_binary(vocabulary);
  return 0;
}
