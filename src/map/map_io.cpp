#include "map/map_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <utility>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/input_file.h"
#include "features/orb/vocabulary_io.h"
#include "map/binary_stream.h"
#include "map/map_io_records.h"
#include "map/map_io_rig.h"
#include "map/rig_fingerprint.h"

namespace geoflow {
namespace {

// "GFMAP", a NUL (not a text file), CR LF (catches text-mode newline conversion).
constexpr uint8_t kMagic[8] = {'G', 'F', 'M', 'A', 'P', 0x00, 0x0D, 0x0A};
constexpr std::size_t kHeaderBytes = 52;         // up to and including the header CRC
constexpr std::size_t kSectionHeaderBytes = 16;  // tag, u64 length, u32 CRC

struct SectionKind {
  const char* tag;
  const char* name;
};
constexpr SectionKind kSections[] = {{"META", "metadata"},  {"RIG ", "rig calibration"}, {"KFRM", "keyframes"},
                                     {"MPTS", "map points"}, {"VOCB", "vocabulary"}};
constexpr std::size_t kNumSections = sizeof(kSections) / sizeof(kSections[0]);
constexpr std::size_t kRequiredSections = 4;  // all but the vocabulary
constexpr std::size_t kVocabularySection = 4;
// The vocabulary section's first byte.
constexpr uint8_t kVocabularyEmbedded = 1;
constexpr uint8_t kVocabularyReference = 2;

// ---- framing ----

std::size_t begin_section(ByteWriter& out, const char* tag) {
  const std::size_t start = out.size();
  out.bytes(tag, 4);
  out.u64(0);  // payload length, patched by end_section
  out.u32(0);  // payload CRC-32, patched by end_section
  out.begin_crc();
  return start;
}
void end_section(ByteWriter& out, std::size_t start) {
  const uint32_t crc = out.end_crc();
  out.patch_u64(start + 4, out.size() - (start + kSectionHeaderBytes));
  out.patch_u32(start + 12, crc);
}
struct Section {
  std::size_t offset = 0;  // of the payload in the file
  std::size_t length = 0;
  bool present = false;
};

// The whole file, mapped read-only (MAP_POPULATE: the kernel fills the pages in one go, far
// cheaper than faulting them in one by one), or read into a buffer where mapping fails.
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    require_input_file(path, "map file");
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(path, std::string("cannot open the map file: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size < 0) {
      ::close(fd);
      throw InputError(path, "cannot read the map file's size");
    }
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
      void* mapped = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (mapped != MAP_FAILED) {
        mapped_ = static_cast<uint8_t*>(mapped);
      } else {
        buffer_.reset(new uint8_t[size_]);
        std::size_t done = 0;
        while (done < size_) {
          const ssize_t n = ::read(fd, buffer_.get() + done, size_ - done);
          if (n < 0 && errno == EINTR) continue;
          if (n <= 0) {
            ::close(fd);
            throw InputError(path, std::string("cannot read the map file: ") + std::strerror(n < 0 ? errno : EIO));
          }
          done += static_cast<std::size_t>(n);
        }
      }
    }
    ::close(fd);
  }
  ~FileBytes() {
    if (mapped_ != nullptr) ::munmap(mapped_, size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;

  const uint8_t* data() const {
    static const uint8_t empty = 0;
    return mapped_ != nullptr ? mapped_ : buffer_ ? buffer_.get() : &empty;
  }
  std::size_t size() const { return size_; }

 private:
  uint8_t* mapped_ = nullptr;
  std::unique_ptr<uint8_t[]> buffer_;
  std::size_t size_ = 0;
};

// The links to save: each good point's observations of good keyframes whose keypoint names the
// point back (the first per keyframe camera), and the same links seen from the keyframes.
struct SavedLinks {
  std::map<KeyFrameId, std::vector<std::vector<MapPointId>>> keyframe_points;
  std::map<MapPointId, std::vector<PointObservation>> point_observations;
};

SavedLinks links_to_save(const Map& map) {
  SavedLinks links;
  for (const auto& [id, kf] : map.all_keyframes()) {
    if (kf->bad) continue;
    auto& cams = links.keyframe_points.emplace_hint(links.keyframe_points.end(), id,
                                                    std::vector<std::vector<MapPointId>>())->second;
    for (const KeyFrameCamera& cam : kf->cameras) cams.emplace_back(cam.features.keypoints.size(), kNoMapPoint);
  }
  for (const auto& [pid, p] : map.all_points()) {
    if (p->bad) continue;
    std::vector<PointObservation>& saved = links.point_observations.emplace_hint(
        links.point_observations.end(), pid, std::vector<PointObservation>())->second;
    for (const PointObservation& o : p->observations) {
      auto it = links.keyframe_points.find(o.keyframe);
      if (it == links.keyframe_points.end()) continue;
      const KeyFrame& kf = *map.keyframe(o.keyframe);
      if (o.camera < 0 || o.camera >= static_cast<int>(kf.cameras.size())) continue;
      const KeyFrameCamera& cam = kf.cameras[static_cast<std::size_t>(o.camera)];
      const std::size_t kp = static_cast<std::size_t>(o.keypoint);
      if (o.keypoint < 0 || kp >= cam.features.keypoints.size() || kp >= cam.point_ids.size() ||
          cam.point_ids[kp] != pid) {
        continue;
      }
      bool seen = false;  // by another keypoint of this keyframe camera
      for (const PointObservation& s : saved) seen = seen || (s.keyframe == o.keyframe && s.camera == o.camera);
      if (seen) continue;
      saved.push_back(o);
      it->second[static_cast<std::size_t>(o.camera)][kp] = pid;
    }
  }
  return links;
}

void write_map_file(int fd, const std::string& name, const Map& map, const Rig& rig,
                    const SavedLinks& links, const MapVocabulary& vocabulary) {
  const bool with_vocabulary = vocabulary.kind != MapVocabulary::Kind::kNone;
  ByteWriter out(fd, name);
  out.begin_crc();
  out.bytes(kMagic, sizeof(kMagic));
  out.u32(kMapFormatVersion);
  out.u32(0);  // flags, none defined
  out.u64(rig_fingerprint(rig));
  out.u32(static_cast<uint32_t>(rig.size()));
  out.u32(static_cast<uint32_t>(kRequiredSections + (with_vocabulary ? 1 : 0)));
  out.u64(links.keyframe_points.size());
  out.u64(links.point_observations.size());
  out.u32(out.end_crc());

  std::size_t start = begin_section(out, kSections[0].tag);
  out.i64(map.next_keyframe_id());
  out.i64(map.next_point_id());
  out.u8(map.inertial() ? 1 : 0);
  end_section(out, start);

  start = begin_section(out, kSections[1].tag);
  map_io::write_rig(out, rig);
  end_section(out, start);

  start = begin_section(out, kSections[2].tag);
  out.u64(links.keyframe_points.size());
  for (const auto& [id, point_ids] : links.keyframe_points) {
    map_io::write_keyframe(out, *map.keyframe(id), point_ids);
  }
  end_section(out, start);

  start = begin_section(out, kSections[3].tag);
  out.u64(links.point_observations.size());
  for (const auto& [pid, observations] : links.point_observations) {
    map_io::write_point(out, *map.point(pid), observations);
  }
  end_section(out, start);

  if (with_vocabulary) {
    start = begin_section(out, kSections[kVocabularySection].tag);
    const bool embedded = vocabulary.kind == MapVocabulary::Kind::kEmbedded;
    out.u8(embedded ? kVocabularyEmbedded : kVocabularyReference);
    out.u64(vocabulary.checksum);
    out.u64(vocabulary.words);
    if (embedded) {
      const std::string bytes = vocabulary_to_binary(*vocabulary.vocabulary);
      out.u64(bytes.size());
      out.bytes(bytes.data(), bytes.size());
    }
    end_section(out, start);
  }
  out.flush();
}

}  // namespace

void save_map(const std::string& path, const Map& map, const Rig& rig, const MapVocabulary& vocabulary) {
  if (vocabulary.kind == MapVocabulary::Kind::kEmbedded && !vocabulary.vocabulary) {
    throw Error("save_map: an embedded vocabulary without its tree (saving " + path + ")");
  }
  if (rig.size() == 0) throw Error("save_map: the rig has no cameras (saving " + path + ")");
  for (const auto& [id, kf] : map.all_keyframes()) {
    if (!kf->bad && kf->cameras.size() != rig.size()) {
      throw Error("save_map: keyframe " + std::to_string(id) + " has " +
                  std::to_string(kf->cameras.size()) + " cameras but the rig has " +
                  std::to_string(rig.size()) + " (saving " + path + ")");
    }
  }
  const SavedLinks links = links_to_save(map);

  // Streamed to a temporary file, flushed to disk and renamed (common/atomic_file.h): `path` is
  // either the old file or the complete new one, whatever happens meanwhile.
  try {
    write_file_atomically(path, [&](int fd, const std::string& tmp) { write_map_file(fd, tmp, map, rig, links, vocabulary); });
  } catch (const Error& e) {
    throw Error(std::string("save_map: ") + e.what());
  }
}

namespace {

// The vocabulary section's payload (see write_map_file).
MapVocabulary read_vocabulary_section(ByteReader& in, const std::string& path) {
  MapVocabulary v;
  const uint8_t kind = in.u8();
  if (kind != kVocabularyEmbedded && kind != kVocabularyReference) {
    in.fail("unknown vocabulary kind " + std::to_string(kind));
  }
  v.checksum = in.u64();
  v.words = in.u64();
  if (kind == kVocabularyReference) {
    v.kind = MapVocabulary::Kind::kReference;
    return v;
  }
  const uint64_t length = in.u64();
  if (length > in.remaining()) in.fail("the embedded vocabulary is longer than the section");
  const std::string bytes(reinterpret_cast<const char*>(in.current()), static_cast<std::size_t>(length));
  in.skip(static_cast<std::size_t>(length));
  auto vocabulary = std::make_shared<const Vocabulary>(parse_vocabulary_binary(bytes, path + " (vocabulary section)"));
  if (vocabulary_identity(*vocabulary) != v.checksum || vocabulary->num_words() != v.words) {
    in.fail("the embedded vocabulary's checksum or word count differs from the one stored beside it");
  }
  v.kind = MapVocabulary::Kind::kEmbedded;
  v.vocabulary = std::move(vocabulary);
  return v;
}

LoadedMap decode_map(const std::string& path, const FileBytes& file, const Rig& rig) {
  const uint8_t* data = file.data();
  ByteReader header(data, file.size(), path, "map header");
  uint8_t magic[8] = {};
  const std::size_t magic_bytes = std::min<std::size_t>(file.size(), 8);
  std::memcpy(magic, data, magic_bytes);
  if (std::memcmp(magic, kMagic, magic_bytes) != 0) {
    throw InputError(path, "not a geoflow map file (bad magic bytes)");
  }
  header.skip(8);
  const uint32_t version = header.u32();
  if (version > kMapFormatVersion) {
    throw InputError(path, "written by a newer geoflow: format version " + std::to_string(version) +
                               ", this build reads up to " + std::to_string(kMapFormatVersion));
  }
  if (version == 0) header.fail("format version 0 does not exist");
  const uint32_t flags = header.u32();
  const uint64_t fingerprint = header.u64();
  const std::size_t num_cameras = header.u32();
  const std::size_t num_sections = header.u32();
  const uint64_t num_keyframes = header.u64();
  const uint64_t num_points = header.u64();
  const uint32_t header_crc = header.u32();
  if (crc32(data, kHeaderBytes - 4) != header_crc) {
    throw InputError(path, "the map header's checksum does not match: the file is corrupt");
  }
  if (flags != 0) header.fail("unknown header flags " + std::to_string(flags));

  // Sections: check every frame and checksum before decoding anything.
  Section sections[kNumSections];
  ByteReader frames(data + kHeaderBytes, file.size() - kHeaderBytes, path, "map sections", kHeaderBytes);
  if (num_sections > frames.remaining() / kSectionHeaderBytes) {
    header.fail("the header lists " + std::to_string(num_sections) + " sections, more than fit in the file");
  }
  for (std::size_t s = 0; s < num_sections; ++s) {
    char tag[5] = {};
    frames.bytes(tag, 4);
    const uint64_t length = frames.u64();
    const uint32_t crc = frames.u32();
    std::size_t kind = kNumSections;
    for (std::size_t k = 0; k < kNumSections; ++k) {
      if (std::memcmp(tag, kSections[k].tag, 4) == 0) kind = k;
    }
    const std::string label = "section " + std::to_string(s) + " ('" + std::string(tag, 4) + "'" +
                              (kind < kNumSections ? std::string(", ") + kSections[kind].name : "") + ")";
    frames.set_context(label);
    if (kind == kNumSections) frames.fail("unknown section tag");
    if (sections[kind].present) frames.fail("the section appears twice");
    if (length > frames.remaining()) {
      frames.fail("the file is truncated: the section has " + std::to_string(length) + " bytes, " +
                  std::to_string(frames.remaining()) + " are left");
    }
    sections[kind] = {frames.file_offset(), static_cast<std::size_t>(length), true};
    if (crc32(frames.current(), static_cast<std::size_t>(length)) != crc) {
      throw InputError(path, "checksum mismatch in " + label + ": the file is corrupt");
    }
    frames.skip(static_cast<std::size_t>(length));
  }
  if (frames.remaining() != 0) {
    frames.set_context("map sections");
    frames.fail(std::to_string(frames.remaining()) + " unexpected bytes after the last section");
  }
  if (sections[kVocabularySection].present && version < 2) {
    header.fail("a format version 1 map has no vocabulary section");
  }
  for (std::size_t k = 0; k < kRequiredSections; ++k) {
    if (!sections[k].present) {
      throw InputError(path, std::string("the ") + kSections[k].name + " section ('" +
                                 kSections[k].tag + "') is missing");
    }
  }
  auto section_reader = [&](std::size_t k) {
    return ByteReader(data + sections[k].offset, sections[k].length, path,
                      kSections[k].name + std::string(" section"), sections[k].offset);
  };
  auto expect_end = [](ByteReader& in) {
    if (in.remaining() != 0) {
      in.set_context("section end");
      in.fail(std::to_string(in.remaining()) + " unexpected bytes at the end of the section");
    }
  };

  // The rig first: a map is only usable with the calibration it was built with.
  ByteReader rig_in = section_reader(1);
  const std::vector<map_io::CameraRecord> file_cameras = map_io::read_rig(rig_in);
  expect_end(rig_in);
  if (fingerprint != rig_fingerprint(rig) || num_cameras != rig.size()) {
    const std::vector<map_io::CameraRecord> rig_cameras = map_io::rig_records(rig);
    throw InputError(path, "map was built with a different calibration (" + map_io::describe_cameras(file_cameras) +
                               ") than the given rig (" + map_io::describe_cameras(rig_cameras) +
                               "): " + map_io::first_difference(file_cameras, rig_cameras));
  }
  // The header's fingerprint matched: the rig section must say the same (a file re-signed after
  // its rig section was edited would otherwise load with a calibration nobody checked).
  if (const std::string d = map_io::record_difference(file_cameras, map_io::rig_records(rig)); !d.empty()) {
    throw InputError(path, "the rig section disagrees with the header's calibration fingerprint: " + d);
  }

  ByteReader meta = section_reader(0);
  const KeyFrameId next_keyframe_id = meta.i64();
  const MapPointId next_point_id = meta.i64();
  int inertial = -1;  // unknown before version 3
  if (version >= 3) {
    inertial = meta.u8();
    if (inertial > 1) meta.fail("the inertial flag is " + std::to_string(inertial) + ", not 0 or 1");
  }
  expect_end(meta);

  ByteReader kf_in = section_reader(2);
  if (kf_in.u64() != num_keyframes) kf_in.fail("the keyframe count differs from the header's");
  std::vector<std::unique_ptr<KeyFrame>> keyframes;
  for (uint64_t k = 0; k < num_keyframes; ++k) {
    keyframes.push_back(map_io::read_keyframe(kf_in, num_cameras));
    if (keyframes.back()->id < 0 || (k > 0 && keyframes.back()->id <= keyframes[k - 1]->id)) {
      kf_in.fail("keyframe ids must be non-negative and increasing");
    }
  }
  expect_end(kf_in);

  ByteReader pt_in = section_reader(3);
  if (pt_in.u64() != num_points) pt_in.fail("the map point count differs from the header's");
  std::vector<std::unique_ptr<MapPoint>> points;
  map_io::RowArena descriptor_rows;
  for (uint64_t k = 0; k < num_points; ++k) {
    points.push_back(map_io::read_point(pt_in, descriptor_rows));
    if (points.back()->id < 0 || (k > 0 && points.back()->id <= points[k - 1]->id)) {
      pt_in.fail("map point ids must be non-negative and increasing");
    }
  }
  expect_end(pt_in);

  // One descriptor shape in the whole map: matching compares any keyframe's rows with any point's.
  {
    int type = -1, cols = 0;
    std::string first;
    auto check_shape = [&](const cv::Mat& d, const std::string& owner) {
      if (d.empty()) return;
      if (type < 0) {
        type = d.type();
        cols = d.cols;
        first = owner;
      } else if (d.type() != type || d.cols != cols) {
        throw InputError(path, "inconsistent map: the descriptors of " + owner + " (" + std::to_string(d.cols) +
                                   " columns, OpenCV type " + std::to_string(d.type()) + ") differ from those of " +
                                   first + " (" + std::to_string(cols) + " columns, OpenCV type " +
                                   std::to_string(type) + ")");
      }
    };
    for (const std::unique_ptr<KeyFrame>& kf : keyframes) {
      for (std::size_t c = 0; c < kf->cameras.size(); ++c) {
        check_shape(kf->cameras[c].features.descriptors,
                    "keyframe " + std::to_string(kf->id) + " camera " + std::to_string(c));
      }
    }
    for (const std::unique_ptr<MapPoint>& p : points) check_shape(p->descriptor, "map point " + std::to_string(p->id));
  }

  // Assemble. Ids are kept: the counter is set to each saved id before it is added.
  auto inconsistent = [&](const std::string& what) {
    throw InputError(path, "inconsistent map: " + what);
  };
  if ((!keyframes.empty() && next_keyframe_id <= keyframes.back()->id) ||
      (!points.empty() && next_point_id <= points.back()->id) || next_keyframe_id < 0 ||
      next_point_id < 0) {
    inconsistent("the next-id counters are not above every saved id");
  }
  auto map = std::make_unique<Map>();
  map->set_rig(std::make_shared<const Rig>(rig));
  std::vector<std::vector<PointObservation>> observations(points.size());
  std::vector<MapPointId> point_order(points.size());
  std::vector<MapPoint*> point_ptrs(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    std::unique_ptr<MapPoint>& p = points[k];
    const MapPointId id = p->id;
    point_order[k] = id;
    observations[k] = std::move(p->observations);
    p->observations.clear();
    const MapPoint saved = *p;
    map->set_next_ids(map->next_keyframe_id(), id);
    if (map->add_point(std::move(p)) != id) inconsistent("map point " + std::to_string(id) + " got another id");
    // The statistics as saved, whatever add_point made of them.
    MapPoint& q = *map->point(id);
    point_ptrs[k] = &q;
    q.descriptor = saved.descriptor;
    q.normal_w = saved.normal_w;
    q.min_distance = saved.min_distance;
    q.max_distance = saved.max_distance;
    q.first_keyframe = saved.first_keyframe;
    q.visible = saved.visible;
    q.found = saved.found;
  }
  struct SavedChain {
    KeyFrameId id, previous, next;
    KeyFrame* loaded;
  };
  std::vector<SavedChain> chain;
  std::vector<std::vector<std::vector<MapPointId>>> point_ids(keyframes.size());
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    std::unique_ptr<KeyFrame>& kf = keyframes[k];
    const KeyFrameId id = kf->id;
    chain.push_back({id, kf->previous, kf->next, kf.get()});
    for (KeyFrameCamera& cam : kf->cameras) {
      point_ids[k].push_back(std::move(cam.point_ids));
      cam.point_ids.assign(cam.features.keypoints.size(), kNoMapPoint);
    }
    map->set_next_ids(id, map->next_point_id());
    if (map->add_keyframe(std::move(kf)) != id) inconsistent("keyframe " + std::to_string(id) + " got another id");
  }
  // previous/next as saved, after checking they pair up (ids are sorted: binary search).
  auto saved_link = [&](KeyFrameId id) -> const SavedChain* {
    auto it = std::lower_bound(chain.begin(), chain.end(), id,
                               [](const SavedChain& c, KeyFrameId v) { return c.id < v; });
    return it != chain.end() && it->id == id ? &*it : nullptr;
  };
  for (const SavedChain& c : chain) {
    const SavedChain* previous = c.previous == kNoKeyFrame ? nullptr : saved_link(c.previous);
    const SavedChain* next = c.next == kNoKeyFrame ? nullptr : saved_link(c.next);
    if ((c.previous != kNoKeyFrame && (previous == nullptr || previous->next != c.id)) ||
        (c.next != kNoKeyFrame && (next == nullptr || next->previous != c.id))) {
      inconsistent("keyframe " + std::to_string(c.id) + "'s previous/next links do not pair up");
    }
  }
  for (const SavedChain& c : chain) {
    KeyFrame& kf = *c.loaded;
    kf.previous = c.previous;
    kf.next = c.next;
  }
  // Observation links, checked in both directions, then set directly (the saved point
  // statistics are kept rather than recomputed).
  std::size_t keyframe_links = 0, point_links = 0;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    KeyFrame& kf = *chain[k].loaded;
    for (std::size_t c = 0; c < kf.cameras.size(); ++c) {
      for (std::size_t i = 0; i < point_ids[k][c].size(); ++i) {
        const MapPointId pid = point_ids[k][c][i];
        if (pid == kNoMapPoint) continue;
        if (!std::binary_search(point_order.begin(), point_order.end(), pid)) {
          inconsistent("keyframe " + std::to_string(chain[k].id) + " refers to unknown map point " +
                       std::to_string(pid));
        }
        kf.cameras[c].point_ids[i] = pid;
        ++keyframe_links;
      }
    }
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    const MapPointId pid = point_order[k];
    std::vector<PointObservation>& obs = observations[k];
    for (std::size_t j = 0; j < obs.size(); ++j) {
      const PointObservation& o = obs[j];
      const SavedChain* link = saved_link(o.keyframe);
      const KeyFrame* kf = link == nullptr ? nullptr : link->loaded;
      auto name = [&] {
        return "map point " + std::to_string(pid) + "'s observation by keyframe " + std::to_string(o.keyframe);
      };
      if (kf == nullptr) inconsistent(name() + ": no such keyframe");
      if (o.camera < 0 || o.camera >= static_cast<int>(kf->cameras.size()) || o.keypoint < 0 ||
          o.keypoint >= static_cast<int>(kf->cameras[static_cast<std::size_t>(o.camera)].size())) {
        inconsistent(name() + ": no camera " + std::to_string(o.camera) + " keypoint " + std::to_string(o.keypoint));
      }
      if (kf->cameras[static_cast<std::size_t>(o.camera)].point_ids[static_cast<std::size_t>(o.keypoint)] != pid) {
        inconsistent(name() + ": the keypoint does not name the point");
      }
      for (std::size_t e = 0; e < j; ++e) {
        if (obs[e].keyframe == o.keyframe && obs[e].camera == o.camera) inconsistent(name() + ": seen twice by one camera");
      }
      ++point_links;
    }
    point_ptrs[k]->observations = std::move(obs);
  }
  if (keyframe_links != point_links) {
    inconsistent(std::to_string(keyframe_links) + " keypoints name map points but the points list " +
                 std::to_string(point_links) + " observations");
  }
  map->set_next_ids(next_keyframe_id, next_point_id);
  if (inertial < 0) {
    inertial = 0;
    for (const auto& [id, kf] : map->all_keyframes()) inertial |= kf->v_w.squaredNorm() > 0.0 ? 1 : 0;
  }
  map->set_inertial(inertial == 1);

  LoadedMap loaded;
  loaded.map = std::move(map);
  if (sections[kVocabularySection].present) {
    ByteReader vocabulary_in = section_reader(kVocabularySection);
    loaded.vocabulary = read_vocabulary_section(vocabulary_in, path);
    expect_end(vocabulary_in);
  }
  return loaded;
}

}  // namespace

std::unique_ptr<Map> load_map(const std::string& path, const Rig& rig) {
  return load_map_with_vocabulary(path, rig).map;
}

LoadedMap load_map_with_vocabulary(const std::string& path, const Rig& rig) {
  const FileBytes data(path);
  try {
    return decode_map(path, data, rig);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    // A value the map or the pre-integration refused, in a file whose checksums matched.
    throw InputError(path, std::string("invalid map content: ") + e.what());
  } catch (const cv::Exception& e) {
    throw InputError(path, std::string("invalid matrix in the map: ") + e.what());
  }
}

}  // namespace geoflow
