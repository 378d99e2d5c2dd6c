#include "features/orb/vocabulary_io.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"

namespace geoflow {
namespace {

constexpr char kMagic[8] = {'G', 'F', 'V', 'O', 'C', 'A', 'B', '\0'};
constexpr std::size_t kHeaderBytes = 40;
constexpr std::size_t kNodeBytes = 45;
constexpr std::size_t kChecksumBytes = 8;

// ---- whole-file reads and writes ----

std::string read_file_bytes(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, std::string("cannot open vocabulary file: ") + std::strerror(errno));
  std::string bytes;
  char buffer[1 << 16];
  if (std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(f.get());
    if (size > 0) bytes.reserve(static_cast<std::size_t>(size));
    std::fseek(f.get(), 0, SEEK_SET);
  }
  for (;;) {
    const std::size_t n = std::fread(buffer, 1, sizeof(buffer), f.get());
    bytes.append(buffer, n);
    if (n < sizeof(buffer)) break;
  }
  if (std::ferror(f.get())) throw InputError(path, "read error");
  return bytes;
}

void write_file_bytes(const std::string& path, const std::string& bytes) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) throw Error("cannot write vocabulary file " + path + ": " + std::strerror(errno));
  if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size()) {
    throw Error("cannot write vocabulary file " + path + ": " + std::strerror(errno));
  }
  FILE* raw = f.release();
  if (std::fclose(raw) != 0) throw Error("cannot write vocabulary file " + path + ": " + std::strerror(errno));
}

// ---- little-endian fields ----

void put_u32(std::string* out, uint32_t v) {
  char b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  out->append(b, 4);
}
void put_u64(std::string* out, uint64_t v) {
  char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
  out->append(b, 8);
}
uint32_t get_u32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
uint64_t get_u64(const char* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
uint64_t double_bits(double d) {
  uint64_t v;
  std::memcpy(&v, &d, 8);
  return v;
}
double bits_double(uint64_t v) {
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

// ---- text tokens ----

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// Reads one whitespace-separated integer or double of [p, end); false when there is none or
// the token is not entirely a number.
template <typename T>
bool next_number(const char*& p, const char* end, T* value) {
  while (p < end && is_space(*p)) ++p;
  if (p == end) return false;
  const char* start = p;
  if (*start == '+' && end - start > 1) ++start;  // from_chars rejects a leading '+'
  const auto [next, ec] = std::from_chars(start, end, *value);
  if (ec != std::errc() || (next < end && !is_space(*next))) return false;
  p = next;
  return true;
}

bool only_space_left(const char* p, const char* end) {
  while (p < end && is_space(*p)) ++p;
  return p == end;
}

std::string format_double(double v) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);  // shortest exact form
  return ec == std::errc() ? std::string(buffer, end) : std::string("0");
}

Vocabulary build(const std::string& source, int k, int levels, int scoring, int weighting,
                 std::vector<VocabularyNode> nodes, int line = 0) {
  try {
    return Vocabulary(k, levels, static_cast<BowWeighting>(weighting), static_cast<BowScoring>(scoring),
                      std::move(nodes));
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(source, e.what(), line);
  }
}

}  // namespace

const char* vocabulary_format_name(VocabularyFormat format) {
  return format == VocabularyFormat::kText ? "text" : "binary";
}

VocabularyFormat parse_vocabulary_format(const std::string& name) {
  if (name == "text" || name == "txt") return VocabularyFormat::kText;
  if (name == "binary" || name == "bin") return VocabularyFormat::kBinary;
  throw Error("unknown vocabulary format '" + name + "' (use text or binary)");
}

uint64_t vocabulary_checksum(const char* data, std::size_t size) {
  // FNV-style multiply-xor over 8-byte words, with an xorshift after each step; every step is
  // a bijection of the state, so any single changed word changes the result.
  uint64_t h = 0xcbf29ce484222325ULL ^ size;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    h = (h ^ get_u64(data + i)) * 0x100000001b3ULL;
    h ^= h >> 29;
  }
  uint64_t tail = 0;
  for (std::size_t j = 0; i + j < size; ++j) tail |= static_cast<uint64_t>(static_cast<unsigned char>(data[i + j])) << (8 * j);
  h = (h ^ tail) * 0x100000001b3ULL;
  h ^= h >> 32;
  return h;
}

// ---- text ----

Vocabulary parse_vocabulary_text(const std::string& text, const std::string& source) {
  const char* p = text.data();
  const char* const end = p + text.size();
  int line_number = 0;
  auto next_line = [&](const char** line_begin, const char** line_end) {
    if (p >= end) return false;
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    *line_begin = p;
    *line_end = nl ? nl : end;
    p = nl ? nl + 1 : end;
    ++line_number;
    return true;
  };

  const char* lb = nullptr;
  const char* le = nullptr;
  // Header.
  for (;;) {
    if (!next_line(&lb, &le)) throw InputError(source, "empty file: expected the header 'k L scoring weighting'");
    if (!only_space_left(lb, le)) break;
  }
  for (const char* c = lb; c < le; ++c) {
    if (*c == '\0' || static_cast<unsigned char>(*c) >= 0x80) {
      throw InputError(source, "neither a DBoW2 text vocabulary nor a geoflow binary one (binary data in the first line, no GFVOCAB magic)", line_number);
    }
  }
  int k = 0, levels = 0, scoring = 0, weighting = 0;
  const char* q = lb;
  if (!next_number(q, le, &k) || !next_number(q, le, &levels) || !next_number(q, le, &scoring) ||
      !next_number(q, le, &weighting) || !only_space_left(q, le)) {
    throw InputError(source, "header must be four integers 'k L scoring weighting'", line_number);
  }
  if (k < 2 || k > 1000 || levels < 1 || levels > 32 || scoring < 0 || scoring > 5 || weighting < 0 || weighting > 3) {
    throw InputError(source,
                     "header values out of range (k in [2, 1000], L in [1, 32], scoring in [0, 5], weighting in [0, 3]): " +
                         std::string(lb, le),
                     line_number);
  }

  std::vector<VocabularyNode> nodes(1);
  // A full tree has (k^(L+1) - 1) / (k - 1) nodes; reserve at most that, bounded by the lines
  // the file can hold (each node line has at least 35 tokens).
  const double full = (std::pow(static_cast<double>(k), levels + 1.0) - 1.0) / (k - 1.0);
  nodes.reserve(static_cast<std::size_t>(std::min(full, static_cast<double>(text.size()) / 70.0 + 2.0)));
  while (next_line(&lb, &le)) {
    if (only_space_left(lb, le)) continue;
    const uint32_t id = static_cast<uint32_t>(nodes.size());
    VocabularyNode node;
    q = lb;
    long long parent = -1;
    int leaf = -1;
    if (!next_number(q, le, &parent) || !next_number(q, le, &leaf)) {
      throw InputError(source, "node line must start with 'parent_id is_leaf'", line_number);
    }
    if (parent < 0 || parent >= static_cast<long long>(id)) {
      throw InputError(source,
                       "node " + std::to_string(id) + " has parent " + std::to_string(parent) +
                           ", which is not an earlier node (0.." + std::to_string(id - 1) + ")",
                       line_number);
    }
    if (leaf != 0 && leaf != 1) throw InputError(source, "is_leaf must be 0 or 1", line_number);
    node.parent = static_cast<uint32_t>(parent);
    node.is_leaf = leaf == 1;
    uint8_t bytes[32];
    for (int b = 0; b < 32; ++b) {
      int v = -1;
      if (!next_number(q, le, &v)) {
        throw InputError(source, "expected 32 descriptor bytes, found " + std::to_string(b), line_number);
      }
      if (v < 0 || v > 255) throw InputError(source, "descriptor byte " + std::to_string(v) + " outside [0, 255]", line_number);
      bytes[b] = static_cast<uint8_t>(v);
    }
    node.descriptor = BinaryDescriptor::from_bytes(bytes);
    if (!next_number(q, le, &node.weight)) throw InputError(source, "missing or malformed weight", line_number);
    if (!std::isfinite(node.weight)) throw InputError(source, "weight is not finite", line_number);
    if (!only_space_left(q, le)) throw InputError(source, "unexpected text after the weight", line_number);
    nodes.push_back(node);
  }
  if (nodes.size() < 2) throw InputError(source, "no node lines after the header");
  return build(source, k, levels, scoring, weighting, std::move(nodes));
}

std::string vocabulary_to_text(const Vocabulary& vocabulary) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  std::string out;
  out.reserve(vocabulary.num_nodes() * 120);
  out += std::to_string(vocabulary.branching()) + " " + std::to_string(vocabulary.levels()) + " " +
         std::to_string(static_cast<int>(vocabulary.scoring())) + " " +
         std::to_string(static_cast<int>(vocabulary.weighting())) + "\n";
  char buffer[32];
  for (std::size_t i = 1; i < vocabulary.num_nodes(); ++i) {
    const VocabularyNode& node = vocabulary.node(static_cast<uint32_t>(i));
    auto put_int = [&](long long v) {
      const auto [e, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
      (void)ec;
      out.append(buffer, e);
      out += ' ';
    };
    put_int(node.parent);
    put_int(node.is_leaf ? 1 : 0);
    uint8_t bytes[32];
    node.descriptor.to_bytes(bytes);
    for (uint8_t b : bytes) put_int(b);
    out += format_double(node.weight);
    out += '\n';
  }
  return out;
}

// ---- binary ----

std::string vocabulary_to_binary(const Vocabulary& vocabulary) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  const std::size_t n = vocabulary.num_nodes() - 1;
  std::string out;
  out.reserve(kHeaderBytes + n * kNodeBytes + kChecksumBytes);
  out.append(kMagic, 8);
  put_u32(&out, kVocabularyBinaryVersion);
  put_u32(&out, static_cast<uint32_t>(vocabulary.branching()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.levels()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.scoring()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.weighting()));
  put_u32(&out, 0);
  put_u64(&out, n);
  for (std::size_t i = 1; i <= n; ++i) {
    const VocabularyNode& node = vocabulary.node(static_cast<uint32_t>(i));
    put_u32(&out, node.parent);
    out += static_cast<char>(node.is_leaf ? 1 : 0);
    uint8_t bytes[32];
    node.descriptor.to_bytes(bytes);
    out.append(reinterpret_cast<const char*>(bytes), 32);
    put_u64(&out, double_bits(node.weight));
  }
  put_u64(&out, vocabulary_checksum(out.data(), out.size()));
  return out;
}

Vocabulary parse_vocabulary_binary(const std::string& bytes, const std::string& source) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    throw InputError(source, "not a geoflow binary vocabulary (wrong magic; expected \"GFVOCAB\")");
  }
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    throw InputError(source, "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                                 std::to_string(kHeaderBytes + kChecksumBytes) + "-byte header and checksum");
  }
  const char* d = bytes.data();
  const uint32_t version = get_u32(d + 8);
  if (version == 0) throw InputError(source, "invalid format version 0");
  if (version > static_cast<uint32_t>(kVocabularyBinaryVersion)) {
    throw InputError(source, "format version " + std::to_string(version) + " is newer than this geoflow reads (" +
                                 std::to_string(kVocabularyBinaryVersion) + ")");
  }
  const uint64_t n = get_u64(d + 32);
  const uint64_t max_nodes = (bytes.size() - kHeaderBytes - kChecksumBytes) / kNodeBytes;
  if (n > max_nodes || bytes.size() != kHeaderBytes + n * kNodeBytes + kChecksumBytes) {
    if (n <= max_nodes) {
      throw InputError(source, std::to_string(bytes.size() - (kHeaderBytes + n * kNodeBytes + kChecksumBytes)) +
                                   " unexpected bytes after the checksum");
    }
    throw InputError(source, "truncated: the header announces " + std::to_string(n) + " nodes (" +
                                 std::to_string(kHeaderBytes + n * kNodeBytes + kChecksumBytes) + " bytes) but the file has " +
                                 std::to_string(bytes.size()) + " bytes");
  }
  const std::size_t payload = bytes.size() - kChecksumBytes;
  if (vocabulary_checksum(d, payload) != get_u64(d + payload)) {
    throw InputError(source, "checksum mismatch: the file is corrupt");
  }
  const uint32_t k = get_u32(d + 12), levels = get_u32(d + 16), scoring = get_u32(d + 20), weighting = get_u32(d + 24);
  if (k > 1000 || levels > 32 || scoring > 5 || weighting > 3) {
    throw InputError(source, "header values out of range (k " + std::to_string(k) + ", L " + std::to_string(levels) +
                                 ", scoring " + std::to_string(scoring) + ", weighting " + std::to_string(weighting) + ")");
  }
  std::vector<VocabularyNode> nodes(static_cast<std::size_t>(n) + 1);
  const char* p = d + kHeaderBytes;
  for (std::size_t i = 1; i <= n; ++i, p += kNodeBytes) {
    VocabularyNode& node = nodes[i];
    node.parent = get_u32(p);
    const unsigned char leaf = static_cast<unsigned char>(p[4]);
    if (leaf > 1) throw InputError(source, "node " + std::to_string(i) + ": is_leaf byte " + std::to_string(leaf) + " is not 0 or 1");
    node.is_leaf = leaf == 1;
    node.descriptor = BinaryDescriptor::from_bytes(reinterpret_cast<const uint8_t*>(p + 5));
    node.weight = bits_double(get_u64(p + 37));
  }
  return build(source, static_cast<int>(k), static_cast<int>(levels), static_cast<int>(scoring),
               static_cast<int>(weighting), std::move(nodes));
}

// ---- files ----

Vocabulary load_vocabulary_text(const std::string& path) { return parse_vocabulary_text(read_file_bytes(path), path); }

Vocabulary load_vocabulary_binary(const std::string& path) {
  return parse_vocabulary_binary(read_file_bytes(path), path);
}

VocabularyFormat detect_vocabulary_format(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, std::string("cannot open vocabulary file: ") + std::strerror(errno));
  char head[8] = {};
  const std::size_t n = std::fread(head, 1, 8, f.get());
  return n == 8 && std::memcmp(head, kMagic, 8) == 0 ? VocabularyFormat::kBinary : VocabularyFormat::kText;
}

Vocabulary load_vocabulary(const std::string& path) {
  const std::string bytes = read_file_bytes(path);
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0) return parse_vocabulary_binary(bytes, path);
  return parse_vocabulary_text(bytes, path);
}

void save_vocabulary_text(const std::string& path, const Vocabulary& vocabulary) {
  write_file_bytes(path, vocabulary_to_text(vocabulary));
}

void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary) {
  write_file_bytes(path, vocabulary_to_binary(vocabulary));
}

void save_vocabulary(const std::string& path, const Vocabulary& vocabulary, VocabularyFormat format) {
  if (format == VocabularyFormat::kText) {
    save_vocabulary_text(path, vocabulary);
  } else {
    save_vocabulary_binary(path, vocabulary);
  }
}

}  // namespace geoflow
