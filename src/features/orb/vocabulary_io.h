// Vocabulary files: DBoW2 / ORB-SLAM's text format (ORBvoc.txt) and geoflow's compact binary
// format (checksummed, loads a 1M-word tree in a fraction of a second).
#pragma once

#include <string>

#include "features/orb/vocabulary.h"

namespace geoflow {

enum class VocabularyFormat { kText, kBinary };

const char* vocabulary_format_name(VocabularyFormat format);  // "text" / "binary"
// "text" / "binary" (also "txt", "bin"); throws Error otherwise.
VocabularyFormat parse_vocabulary_format(const std::string& name);

// Text format (DBoW2's TemplatedVocabulary::saveToTextFile as ORB-SLAM2/3 use it):
//   line 1: k L scoring weighting      (DBoW2's enum values, e.g. "10 6 0 0")
//   then one line per node except the root, in node-id order (ids 1, 2, ...):
//   parent_id is_leaf b0 b1 ... b31 weight
// with the 32 descriptor bytes as decimal integers. Blank lines are ignored, CR LF accepted.
// DBoW2's own readers accept k <= 20 and L <= 10 only.
Vocabulary parse_vocabulary_text(const std::string& text, const std::string& source_name);
std::string vocabulary_to_text(const Vocabulary& vocabulary);

// Binary format, little-endian:
//   0  char[8] magic "GFVOCAB\0"      8  u32 version (1)
//   12 u32 k   16 u32 L   20 u32 scoring   24 u32 weighting   28 u32 reserved (0)
//   32 u64 node count n (without the root)
//   40 n nodes of 45 bytes: u32 parent, u8 is_leaf, 32 descriptor bytes, f64 weight
//   40 + 45 n: u64 checksum of every byte before it
// The same vocabulary always gives the same bytes.
constexpr int kVocabularyBinaryVersion = 1;
Vocabulary parse_vocabulary_binary(const std::string& bytes, const std::string& source_name);
std::string vocabulary_to_binary(const Vocabulary& vocabulary);

// Files. Readers throw InputError naming the file (and the line, for text) on a missing,
// truncated, corrupt, wrong-magic, newer-version or structurally invalid file; writers throw
// Error when the file cannot be written.
Vocabulary load_vocabulary_text(const std::string& path);
Vocabulary load_vocabulary_binary(const std::string& path);
// Either format, told apart by the binary magic.
Vocabulary load_vocabulary(const std::string& path);
VocabularyFormat detect_vocabulary_format(const std::string& path);
void save_vocabulary_text(const std::string& path, const Vocabulary& vocabulary);
void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary);
void save_vocabulary(const std::string& path, const Vocabulary& vocabulary,
                     VocabularyFormat format);

// 64-bit checksum used by the binary format (exposed for tests and other binary formats).
uint64_t vocabulary_checksum(const char* data, std::size_t size);

}  // namespace geoflow
