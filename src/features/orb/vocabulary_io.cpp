#include "features/orb/vocabulary_io.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/input_file.h"

namespace geoflow {
namespace {

constexpr char kMagic[8] = {'G', 'F', 'V', 'O', 'C', 'A', 'B', '\0'};
constexpr std::size_t kHeaderBytes = 40;
constexpr std::size_t kNodeBytes = 45;
constexpr std::size_t kChecksumBytes = 8;

// ---- whole-file reads and writes ----

// fopen opens a directory too, and its "size" then makes a nonsense allocation: a path that
// exists but is no regular file is refused by name (a missing one is fopen's to report).
void reject_non_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) require_input_file(path, "vocabulary file");
}

std::string read_file_bytes(const std::string& path) {
  reject_non_file(path);
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f)
    throw InputError(path, std::string("cannot open vocabulary file: ") + std::strerror(errno));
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
  for (int i = 0; i < 4; ++i)
    v |= static_cast<uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
uint64_t get_u64(const char* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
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

// FNV-style multiply-xor over 8-byte little-endian words, with an xorshift after each step;
// every step is a bijection of the state, so any single changed word changes the result.
// Streaming: update() may be called with pieces of any size.
class Checksum64 {
 public:
  explicit Checksum64(uint64_t total_size) : h_(0xcbf29ce484222325ULL ^ total_size) {}
  void update(const char* data, std::size_t size) {
    std::size_t i = 0;
    if (pending_size_ > 0) {
      const std::size_t take = std::min<std::size_t>(8 - pending_size_, size);
      std::memcpy(pending_ + pending_size_, data, take);
      pending_size_ += take;
      i = take;
      if (pending_size_ < 8) return;
      mix(get_u64(pending_));
      pending_size_ = 0;
    }
    for (; i + 8 <= size; i += 8) mix(get_u64(data + i));
    pending_size_ = size - i;  // < 8
    std::memcpy(pending_, data + i, pending_size_);
  }
  uint64_t finish() const {
    uint64_t tail = 0;
    for (std::size_t j = 0; j < pending_size_; ++j) {
      tail |= static_cast<uint64_t>(static_cast<unsigned char>(pending_[j])) << (8 * j);
    }
    uint64_t h = (h_ ^ tail) * 0x100000001b3ULL;
    return h ^ (h >> 32);
  }

 private:
  void mix(uint64_t word) {
    h_ = (h_ ^ word) * 0x100000001b3ULL;
    h_ ^= h_ >> 29;
  }
  uint64_t h_;
  char pending_[8] = {};
  std::size_t pending_size_ = 0;
};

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
    return Vocabulary(k, levels, static_cast<BowWeighting>(weighting),
                      static_cast<BowScoring>(scoring), std::move(nodes));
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
  Checksum64 checksum(size);
  checksum.update(data, size);
  return checksum.finish();
}

// ---- text ----

Vocabulary parse_vocabulary_text(const std::string& text, const std::string& source) {
  const char* p = text.data();
  const char* const end = p + text.size();
  int line_number = 0;
  auto next_line = [&](const char** line_begin, const char** line_end) {
    if (p >= end) return false;
    const char* nl =
        static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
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
    if (!next_line(&lb, &le))
      throw InputError(source, "empty file: expected the header 'k L scoring weighting'");
    if (!only_space_left(lb, le)) break;
  }
  for (const char* c = lb; c < le; ++c) {
    if (*c == '\0' || static_cast<unsigned char>(*c) >= 0x80) {
      throw InputError(source,
                       "neither a DBoW2 text vocabulary nor a geoflow binary one (binary data in "
                       "the first line, no GFVOCAB magic)",
                       line_number);
    }
  }
  int k = 0, levels = 0, scoring = 0, weighting = 0;
  const char* q = lb;
  if (!next_number(q, le, &k) || !next_number(q, le, &levels) || !next_number(q, le, &scoring) ||
      !next_number(q, le, &weighting) || !only_space_left(q, le)) {
    throw InputError(source, "header must be four integers 'k L scoring weighting'", line_number);
  }
  if (k < 2 || k > 1000 || levels < 1 || levels > 32 || scoring < 0 || scoring > 5 ||
      weighting < 0 || weighting > 3) {
    throw InputError(source,
                     "header values out of range (k in [2, 1000], L in [1, 32], scoring in [0, 5], "
                     "weighting in [0, 3]): " +
                         std::string(lb, le),
                     line_number);
  }

  std::vector<VocabularyNode> nodes(1);
  // A full tree has (k^(L+1) - 1) / (k - 1) nodes; reserve at most that, bounded by the lines
  // the file can hold (each node line has at least 35 tokens).
  const double full = (std::pow(static_cast<double>(k), levels + 1.0) - 1.0) / (k - 1.0);
  nodes.reserve(
      static_cast<std::size_t>(std::min(full, static_cast<double>(text.size()) / 70.0 + 2.0)));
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
        throw InputError(source, "expected 32 descriptor bytes, found " + std::to_string(b),
                         line_number);
      }
      if (v < 0 || v > 255)
        throw InputError(source, "descriptor byte " + std::to_string(v) + " outside [0, 255]",
                         line_number);
      bytes[b] = static_cast<uint8_t>(v);
    }
    node.descriptor = BinaryDescriptor::from_bytes(bytes);
    if (!next_number(q, le, &node.weight))
      throw InputError(source, "missing or malformed weight", line_number);
    if (!std::isfinite(node.weight)) throw InputError(source, "weight is not finite", line_number);
    if (!only_space_left(q, le))
      throw InputError(source, "unexpected text after the weight", line_number);
    nodes.push_back(node);
  }
  if (nodes.size() < 2) throw InputError(source, "no node lines after the header");
  return build(source, k, levels, scoring, weighting, std::move(nodes));
}

namespace {

// Formats in pieces of about 1 MB handed to sink(data, size).
template <typename Sink>
void write_text(const Vocabulary& vocabulary, Sink&& sink) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  std::string out = std::to_string(vocabulary.branching()) + " " +
                    std::to_string(vocabulary.levels()) + " " +
                    std::to_string(static_cast<int>(vocabulary.scoring())) + " " +
                    std::to_string(static_cast<int>(vocabulary.weighting())) + "\n";
  out.reserve(1 << 20);
  char buffer[32];
  auto put_int = [&](long long v) {
    const auto [e, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
    (void)ec;
    out.append(buffer, e);
    out += ' ';
  };
  for (std::size_t i = 1; i < vocabulary.num_nodes(); ++i) {
    const VocabularyNode& node = vocabulary.node(static_cast<uint32_t>(i));
    put_int(node.parent);
    put_int(node.is_leaf ? 1 : 0);
    uint8_t bytes[32];
    node.descriptor.to_bytes(bytes);
    for (uint8_t b : bytes) put_int(b);
    out += format_double(node.weight);
    out += '\n';
    if (out.size() > (1 << 20) - 256) {
      sink(out.data(), out.size());
      out.clear();
    }
  }
  sink(out.data(), out.size());
}

}  // namespace

std::string vocabulary_to_text(const Vocabulary& vocabulary) {
  std::string text;
  write_text(vocabulary, [&text](const char* data, std::size_t size) { text.append(data, size); });
  return text;
}

// ---- binary ----

namespace {

constexpr std::size_t kChunkNodes = 1 << 14;  // nodes per read/write chunk (~740 kB)

std::string binary_header(const Vocabulary& vocabulary) {
  std::string out(kMagic, 8);
  put_u32(&out, kVocabularyBinaryVersion);
  put_u32(&out, static_cast<uint32_t>(vocabulary.branching()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.levels()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.scoring()));
  put_u32(&out, static_cast<uint32_t>(vocabulary.weighting()));
  put_u32(&out, 0);
  put_u64(&out, vocabulary.num_nodes() - 1);
  return out;
}

// Serialises in chunks, so a 50 MB file never sits in memory twice: sink(data, size).
template <typename Sink>
void write_binary(const Vocabulary& vocabulary, Sink&& sink) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  const std::size_t n = vocabulary.num_nodes() - 1;
  Checksum64 checksum(kHeaderBytes + n * kNodeBytes);
  const std::string header = binary_header(vocabulary);
  checksum.update(header.data(), header.size());
  sink(header.data(), header.size());
  std::vector<char> chunk(kChunkNodes * kNodeBytes);
  for (std::size_t first = 1; first <= n; first += kChunkNodes) {
    const std::size_t count = std::min(kChunkNodes, n + 1 - first);
    char* p = chunk.data();
    for (std::size_t i = first; i < first + count; ++i, p += kNodeBytes) {
      const VocabularyNode& node = vocabulary.node(static_cast<uint32_t>(i));
      for (int b = 0; b < 4; ++b) p[b] = static_cast<char>((node.parent >> (8 * b)) & 0xff);
      p[4] = static_cast<char>(node.is_leaf ? 1 : 0);
      node.descriptor.to_bytes(reinterpret_cast<uint8_t*>(p + 5));
      const uint64_t w = double_bits(node.weight);
      for (int b = 0; b < 8; ++b) p[37 + b] = static_cast<char>((w >> (8 * b)) & 0xff);
    }
    checksum.update(chunk.data(), count * kNodeBytes);
    sink(chunk.data(), count * kNodeBytes);
  }
  std::string trailer;
  put_u64(&trailer, checksum.finish());
  sink(trailer.data(), trailer.size());
}

// Parses `size` bytes delivered by read(dst, n) (which returns how many bytes it gave), chunk
// by chunk: the checksum is verified before any content error is reported, so a damaged file
// reads as corrupt rather than as a confusing tree error.
template <typename Read>
Vocabulary read_binary(uint64_t size, Read&& read, const std::string& source) {
  char header[kHeaderBytes];
  const std::size_t got =
      read(header, static_cast<std::size_t>(std::min<uint64_t>(size, kHeaderBytes)));
  if (got < 8 || std::memcmp(header, kMagic, 8) != 0) {
    throw InputError(source, "not a geoflow binary vocabulary (wrong magic; expected \"GFVOCAB\")");
  }
  if (size < kHeaderBytes + kChecksumBytes || got < kHeaderBytes) {
    throw InputError(source, "truncated: " + std::to_string(size) + " bytes, shorter than the " +
                                 std::to_string(kHeaderBytes + kChecksumBytes) +
                                 "-byte header and checksum");
  }
  const uint32_t version = get_u32(header + 8);
  if (version == 0) throw InputError(source, "invalid format version 0");
  if (version > static_cast<uint32_t>(kVocabularyBinaryVersion)) {
    throw InputError(source, "format version " + std::to_string(version) +
                                 " is newer than this geoflow reads (" +
                                 std::to_string(kVocabularyBinaryVersion) + ")");
  }
  const uint64_t n = get_u64(header + 32);
  const uint64_t max_nodes = (size - kHeaderBytes - kChecksumBytes) / kNodeBytes;
  if (n > max_nodes) {
    throw InputError(source, "truncated: the header announces " + std::to_string(n) + " nodes (" +
                                 std::to_string(kHeaderBytes + n * kNodeBytes + kChecksumBytes) +
                                 " bytes) but the file has " + std::to_string(size) + " bytes");
  }
  const uint64_t expected = kHeaderBytes + n * kNodeBytes + kChecksumBytes;
  if (size != expected)
    throw InputError(source,
                     std::to_string(size - expected) + " unexpected bytes after the checksum");

  Checksum64 checksum(expected - kChecksumBytes);
  checksum.update(header, kHeaderBytes);
  std::vector<VocabularyNode> nodes(static_cast<std::size_t>(n) + 1);
  std::vector<char> chunk(kChunkNodes * kNodeBytes);
  uint64_t bad_leaf_node = 0;
  for (std::size_t first = 1; first <= n; first += kChunkNodes) {
    const std::size_t count =
        static_cast<std::size_t>(std::min<uint64_t>(kChunkNodes, n + 1 - first));
    if (read(chunk.data(), count * kNodeBytes) != count * kNodeBytes) {
      throw InputError(source, "read error or file shrank while reading");
    }
    checksum.update(chunk.data(), count * kNodeBytes);
    const char* p = chunk.data();
    for (std::size_t i = first; i < first + count; ++i, p += kNodeBytes) {
      VocabularyNode& node = nodes[i];
      node.parent = get_u32(p);
      const unsigned char leaf = static_cast<unsigned char>(p[4]);
      if (leaf > 1 && bad_leaf_node == 0) bad_leaf_node = i;
      node.is_leaf = leaf == 1;
      node.descriptor = BinaryDescriptor::from_bytes(reinterpret_cast<const uint8_t*>(p + 5));
      node.weight = bits_double(get_u64(p + 37));
    }
  }
  char trailer[kChecksumBytes];
  if (read(trailer, kChecksumBytes) != kChecksumBytes)
    throw InputError(source, "read error at the checksum");
  if (checksum.finish() != get_u64(trailer))
    throw InputError(source, "checksum mismatch: the file is corrupt");
  if (bad_leaf_node != 0)
    throw InputError(source,
                     "node " + std::to_string(bad_leaf_node) + ": is_leaf byte is not 0 or 1");
  const uint32_t k = get_u32(header + 12), levels = get_u32(header + 16),
                 scoring = get_u32(header + 20), weighting = get_u32(header + 24);
  if (k > 1000 || levels > 32 || scoring > 5 || weighting > 3) {
    throw InputError(source, "header values out of range (k " + std::to_string(k) + ", L " +
                                 std::to_string(levels) + ", scoring " + std::to_string(scoring) +
                                 ", weighting " + std::to_string(weighting) + ")");
  }
  return build(source, static_cast<int>(k), static_cast<int>(levels), static_cast<int>(scoring),
               static_cast<int>(weighting), std::move(nodes));
}

using FilePtr = std::unique_ptr<FILE, int (*)(FILE*)>;

FilePtr open_for_reading(const std::string& path) {
  reject_non_file(path);
  FilePtr f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f)
    throw InputError(path, std::string("cannot open vocabulary file: ") + std::strerror(errno));
  return f;
}

uint64_t file_size(FILE* f, const std::string& path) {
  if (std::fseek(f, 0, SEEK_END) != 0) throw InputError(path, "cannot seek (not a regular file?)");
  const long size = std::ftell(f);
  if (size < 0 || std::fseek(f, 0, SEEK_SET) != 0)
    throw InputError(path, "cannot seek (not a regular file?)");
  return static_cast<uint64_t>(size);
}

Vocabulary read_binary_file(FILE* f, uint64_t size, const std::string& path) {
  return read_binary(
      size, [f](char* dst, std::size_t n) { return std::fread(dst, 1, n, f); }, path);
}

using ChunkSink = std::function<void(const char*, std::size_t)>;

// Streams the chunks `fill` produces to `path` atomically (common/atomic_file.h), buffered.
void write_vocabulary_file(const std::string& path, const std::function<void(const ChunkSink&)>& fill) {
  write_file_atomically(path, [&](int fd, const std::string& tmp) {
    std::string buffer;
    const std::size_t kChunk = std::size_t{1} << 20;
    buffer.reserve(kChunk);
    fill([&](const char* data, std::size_t size) {
      buffer.append(data, size);
      if (buffer.size() >= kChunk) {
        write_all(fd, buffer.data(), buffer.size(), tmp);
        buffer.clear();
      }
    });
    write_all(fd, buffer.data(), buffer.size(), tmp);
  });
}

}  // namespace

std::string vocabulary_to_binary(const Vocabulary& vocabulary) {
  std::string out;
  out.reserve(kHeaderBytes +
              (vocabulary.num_nodes() > 0 ? vocabulary.num_nodes() - 1 : 0) * kNodeBytes +
              kChecksumBytes);
  write_binary(vocabulary, [&out](const char* data, std::size_t size) { out.append(data, size); });
  return out;
}

Vocabulary parse_vocabulary_binary(const std::string& bytes, const std::string& source) {
  std::size_t offset = 0;
  return read_binary(
      bytes.size(),
      [&](char* dst, std::size_t n) {
        const std::size_t give = std::min(n, bytes.size() - offset);
        std::memcpy(dst, bytes.data() + offset, give);
        offset += give;
        return give;
      },
      source);
}

// ---- files ----

Vocabulary load_vocabulary_text(const std::string& path) {
  return parse_vocabulary_text(read_file_bytes(path), path);
}

Vocabulary load_vocabulary_binary(const std::string& path) {
  FilePtr f = open_for_reading(path);
  const uint64_t size = file_size(f.get(), path);
  return read_binary_file(f.get(), size, path);
}

VocabularyFormat detect_vocabulary_format(const std::string& path) {
  FilePtr f = open_for_reading(path);
  char head[8] = {};
  const std::size_t n = std::fread(head, 1, 8, f.get());
  return n == 8 && std::memcmp(head, kMagic, 8) == 0 ? VocabularyFormat::kBinary
                                                     : VocabularyFormat::kText;
}

Vocabulary load_vocabulary(const std::string& path) {
  if (detect_vocabulary_format(path) == VocabularyFormat::kBinary)
    return load_vocabulary_binary(path);
  return load_vocabulary_text(path);
}

void save_vocabulary_text(const std::string& path, const Vocabulary& vocabulary) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  write_vocabulary_file(path, [&](const ChunkSink& sink) { write_text(vocabulary, sink); });
}

void save_vocabulary_binary(const std::string& path, const Vocabulary& vocabulary) {
  if (vocabulary.empty()) throw Error("cannot write an empty vocabulary");
  write_vocabulary_file(path, [&](const ChunkSink& sink) { write_binary(vocabulary, sink); });
}

void save_vocabulary(const std::string& path, const Vocabulary& vocabulary,
                     VocabularyFormat format) {
  if (format == VocabularyFormat::kText) {
    save_vocabulary_text(path, vocabulary);
  } else {
    save_vocabulary_binary(path, vocabulary);
  }
}

}  // namespace geoflow
