// Vocabulary files: the DBoW2 / ORB-SLAM text format and geoflow's binary format, round trips
// and every kind of bad file.
#include "features/orb/vocabulary_io.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "common/error.h"
#include "features/orb/vocabulary_training.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

class VocabularyIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("geoflow_vocabulary_io_" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static void write(const std::string& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary);
    f << bytes;
  }
  static std::string read(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  fs::path dir_;
};

// Expects fn() to throw InputError naming `file` (and `line` when > 0) with `fragment` in it.
template <typename F>
void expect_input_error(F&& fn, const std::string& file, const std::string& fragment,
                        int line = 0) {
  try {
    fn();
    ADD_FAILURE() << "no error for " << file << " (expected '" << fragment << "')";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    if (line > 0) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
  }
}

// A 2-level, k = 3 vocabulary written by hand in the ORBvoc.txt layout: "k L scoring
// weighting", then "parent is_leaf 32 bytes weight" per node (root omitted).
std::string small_orbvoc_text() {
  std::string text = "3 2  0 0\n";  // DBoW2 writes two spaces before the scoring
  auto line = [&](int parent, int leaf, int byte0, const std::string& weight) {
    text += std::to_string(parent) + " " + std::to_string(leaf);
    for (int b = 0; b < 32; ++b) text += " " + std::to_string(b == 0 ? byte0 : (b * 7) % 256);
    text += " " + weight + "\n";
  };
  line(0, 0, 0, "0");           // node 1
  line(0, 0, 255, "0");         // node 2
  line(1, 1, 1, "0.693147");    // node 3: word 0
  line(1, 1, 3, "1.38629");     // node 4: word 1
  line(2, 1, 254, "2.07944");   // node 5: word 2
  line(0, 1, 128, "0.287682");  // node 6: a leaf at level 1, word 3
  line(2, 1, 252, "0");         // node 7: word 4 (a stop word)
  return text;
}

Vocabulary trained_vocabulary(int k, int levels, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<BinaryDescriptor>> images(6);
  for (auto& image : images) {
    for (int i = 0; i < 120; ++i) {
      BinaryDescriptor d;
      for (auto& w : d.words) w = rng();
      image.push_back(d);
    }
  }
  VocabularyTrainingOptions options;
  options.branching = k;
  options.levels = levels;
  options.seed = seed;
  return train_vocabulary(images, options).vocabulary;
}

void expect_same(const Vocabulary& a, const Vocabulary& b) {
  ASSERT_EQ(a.num_nodes(), b.num_nodes());
  EXPECT_EQ(a.branching(), b.branching());
  EXPECT_EQ(a.levels(), b.levels());
  EXPECT_EQ(a.scoring(), b.scoring());
  EXPECT_EQ(a.weighting(), b.weighting());
  for (uint32_t i = 0; i < a.num_nodes(); ++i) {
    EXPECT_EQ(a.node(i).parent, b.node(i).parent);
    EXPECT_EQ(a.node(i).is_leaf, b.node(i).is_leaf);
    EXPECT_EQ(a.node(i).descriptor, b.node(i).descriptor);
    EXPECT_EQ(a.node(i).weight,
              b.node(i).weight);  // exact: the text writer prints round-trip doubles
  }
}

TEST_F(VocabularyIoTest, ReadsTheOrbSlamTextFormat) {
  write(path("ORBvoc.txt"), small_orbvoc_text());
  const Vocabulary voc = load_vocabulary(path("ORBvoc.txt"));
  EXPECT_EQ(detect_vocabulary_format(path("ORBvoc.txt")), VocabularyFormat::kText);
  EXPECT_EQ(voc.branching(), 3);
  EXPECT_EQ(voc.levels(), 2);
  EXPECT_EQ(voc.scoring(), BowScoring::kL1);
  EXPECT_EQ(voc.weighting(), BowWeighting::kTfIdf);
  EXPECT_EQ(voc.num_nodes(), 8u);
  ASSERT_EQ(voc.num_words(), 5u);
  // Words are the leaves in node order.
  EXPECT_EQ(voc.word_node(0), 3u);
  EXPECT_EQ(voc.word_node(3), 6u);
  EXPECT_EQ(voc.word_node(4), 7u);
  EXPECT_EQ(voc.node_level(6), 1);
  EXPECT_EQ(voc.node(5).parent, 2u);
  EXPECT_DOUBLE_EQ(voc.word_weight(1), 1.38629);
  EXPECT_EQ(voc.node(4).descriptor.byte(0), 3);
  EXPECT_EQ(voc.node(4).descriptor.byte(5), 35);
  EXPECT_EQ(voc.children(0), (std::vector<uint32_t>{1, 2, 6}));
  // A descriptor equal to node 4's goes to word 1 (node 1 is nearer than 2 and 6 by byte 0).
  EXPECT_EQ(voc.transform(voc.node(4).descriptor), 1u);

  // Text round trip: same nodes; the DBoW2-readable layout survives.
  save_vocabulary_text(path("copy.txt"), voc);
  const std::string copy = read(path("copy.txt"));
  EXPECT_EQ(copy.substr(0, copy.find('\n')), "3 2 0 0");
  expect_same(voc, load_vocabulary_text(path("copy.txt")));
  save_vocabulary_text(path("copy2.txt"), load_vocabulary_text(path("copy.txt")));
  EXPECT_EQ(read(path("copy2.txt")), copy);
}

TEST_F(VocabularyIoTest, TextAcceptsCrLfAndBlankLines) {
  std::string text = small_orbvoc_text();
  std::string crlf;
  for (char c : text) {
    if (c == '\n')
      crlf += "\r\n";
    else
      crlf += c;
  }
  write(path("crlf.txt"), crlf + "\r\n\n");
  const Vocabulary voc = load_vocabulary(path("crlf.txt"));
  EXPECT_EQ(voc.num_words(), 5u);
}

TEST_F(VocabularyIoTest, TrainedVocabularyRoundTripsThroughBothFormats) {
  const Vocabulary voc = trained_vocabulary(5, 3, 17);
  save_vocabulary(path("v.txt"), voc, VocabularyFormat::kText);
  save_vocabulary(path("v.bin"), voc, VocabularyFormat::kBinary);
  EXPECT_EQ(detect_vocabulary_format(path("v.bin")), VocabularyFormat::kBinary);
  const Vocabulary from_text = load_vocabulary(path("v.txt"));
  const Vocabulary from_binary = load_vocabulary(path("v.bin"));
  expect_same(voc, from_text);
  expect_same(voc, from_binary);
  // Save -> load -> save gives identical bytes, and text -> binary equals direct binary.
  save_vocabulary_binary(path("v2.bin"), from_binary);
  EXPECT_EQ(read(path("v2.bin")), read(path("v.bin")));
  save_vocabulary_binary(path("v3.bin"), from_text);
  EXPECT_EQ(read(path("v3.bin")), read(path("v.bin")));
  EXPECT_EQ(read(path("v.bin")).size(), 40u + 45u * (voc.num_nodes() - 1) + 8u);
}

TEST_F(VocabularyIoTest, BinaryErrors) {
  const Vocabulary voc = trained_vocabulary(4, 2, 3);
  const std::string good = vocabulary_to_binary(voc);

  const std::string truncated = path("truncated.bin");
  write(truncated, good.substr(0, good.size() - 50));
  expect_input_error([&] { load_vocabulary(truncated); }, truncated, "truncated");
  write(truncated, good.substr(0, 20));
  expect_input_error([&] { load_vocabulary_binary(truncated); }, truncated, "truncated");

  const std::string corrupt = path("corrupt.bin");
  std::string c = good;
  c[40 + 45 * 3 + 10] ^= 0x10;  // one descriptor bit of node 4
  write(corrupt, c);
  expect_input_error([&] { load_vocabulary(corrupt); }, corrupt, "checksum");
  c = good;
  c[c.size() - 1] ^= 1;  // the checksum itself
  write(corrupt, c);
  expect_input_error([&] { load_vocabulary(corrupt); }, corrupt, "checksum");

  const std::string magic = path("magic.bin");
  c = good;
  c[3] = 'X';
  write(magic, c);
  expect_input_error([&] { load_vocabulary_binary(magic); }, magic, "wrong magic");
  // Auto-detection falls back to text and says it is neither.
  expect_input_error([&] { load_vocabulary(magic); }, magic, "neither", 1);

  const std::string newer = path("newer.bin");
  c = good;
  c[8] = 2;
  write(newer, c);
  expect_input_error([&] { load_vocabulary(newer); }, newer, "newer");

  const std::string extra = path("extra.bin");
  write(extra, good + "xyz");
  expect_input_error([&] { load_vocabulary(extra); }, extra, "unexpected bytes");

  // Structurally bad content with a valid checksum: the tree check names the file too.
  std::string bad = good.substr(0, good.size() - 8);
  bad[40 + 0] = 5;  // node 1's parent := 5 (after it)
  const uint64_t sum = vocabulary_checksum(bad.data(), bad.size());
  for (int i = 0; i < 8; ++i) bad += static_cast<char>((sum >> (8 * i)) & 0xff);
  const std::string tree = path("tree.bin");
  write(tree, bad);
  expect_input_error([&] { load_vocabulary(tree); }, tree, "parent");

  const std::string missing = path("missing.bin");
  expect_input_error([&] { load_vocabulary(missing); }, missing, "cannot open");
  expect_input_error([&] { detect_vocabulary_format(missing); }, missing, "cannot open");
}

TEST_F(VocabularyIoTest, TextErrorsNameTheLine) {
  const std::string p = path("bad.txt");
  auto try_text = [&](const std::string& text, const std::string& fragment, int line) {
    write(p, text);
    expect_input_error([&] { load_vocabulary_text(p); }, p, fragment, line);
  };
  const std::string good = small_orbvoc_text();
  const std::string header = good.substr(0, good.find('\n') + 1);
  const std::string body = good.substr(header.size());
  const std::string first_node = body.substr(0, body.find('\n') + 1);

  try_text("", "empty file", 0);
  try_text("3 2 0\n" + body, "header", 1);
  try_text("3 2 0 x\n" + body, "header", 1);
  try_text("1 2 0 0\n" + body, "out of range", 1);
  try_text("3 2 7 0\n" + body, "out of range", 1);
  try_text(header, "no node lines", 0);
  try_text(header + "0 1 1 2 3\n", "32 descriptor bytes", 2);
  try_text(header + first_node + "0 1" + std::string(32 * 2, ' ').replace(1, 3, "300") + "\n",
           "descriptor", 3);
  std::string no_weight = first_node.substr(0, first_node.rfind(' ')) + "\n";
  try_text(header + no_weight, "weight", 2);
  std::string bad_weight = first_node.substr(0, first_node.rfind(' ')) + " 1.5abc\n";
  try_text(header + bad_weight, "weight", 2);
  std::string inf_weight = first_node.substr(0, first_node.rfind(' ')) + " inf\n";
  try_text(header + inf_weight, "not finite", 2);
  std::string trailing = first_node.substr(0, first_node.size() - 1) + " 7\n";
  try_text(header + trailing, "after the weight", 2);
  try_text(header + "4" + first_node.substr(1), "not an earlier node", 2);
  try_text(header + "-1" + first_node.substr(1), "not an earlier node", 2);
  try_text(header + "0 2" + first_node.substr(3), "is_leaf", 2);
  // Node 1 declared inner but nothing below it: caught by the tree check.
  try_text(header + first_node, "no children", 0);
}

TEST_F(VocabularyIoTest, FormatNames) {
  EXPECT_EQ(parse_vocabulary_format("text"), VocabularyFormat::kText);
  EXPECT_EQ(parse_vocabulary_format("bin"), VocabularyFormat::kBinary);
  EXPECT_STREQ(vocabulary_format_name(VocabularyFormat::kBinary), "binary");
  EXPECT_THROW(parse_vocabulary_format("yaml"), Error);
  EXPECT_THROW(vocabulary_to_binary(Vocabulary()), Error);
  EXPECT_THROW(save_vocabulary_binary(path("no/such/dir/v.bin"), trained_vocabulary(3, 2, 1)),
               Error);
}

TEST(VocabularyChecksum, EverySingleByteChangeIsDetected) {
  std::mt19937_64 rng(2);
  std::string data(257, '\0');
  for (char& c : data) c = static_cast<char>(rng() & 0xff);
  const uint64_t h = vocabulary_checksum(data.data(), data.size());
  for (std::size_t i = 0; i < data.size(); ++i) {
    std::string changed = data;
    changed[i] ^= static_cast<char>(1 + (i % 255));
    EXPECT_NE(vocabulary_checksum(changed.data(), changed.size()), h) << i;
  }
  EXPECT_NE(vocabulary_checksum(data.data(), data.size() - 1), h);
}

}  // namespace
}  // namespace geoflow
