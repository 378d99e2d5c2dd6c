// Map persistence: saves a Map (good keyframes and map points, their links, IMU pre-integrations,
// descriptors, id counters) to a versioned, checksummed binary file and loads it back.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "camera/rig.h"
#include "map/map.h"
#include "map/map_vocabulary.h"

namespace geoflow {

// The format version this build writes, and the newest it reads (docs/map_format.md). Version 2
// added the optional vocabulary section, version 3 the inertial flag (Map::inertial); older
// files still load (without a vocabulary; inertial when a keyframe has a velocity, as readers
// of those versions guessed).
constexpr uint32_t kMapFormatVersion = 3;

// Writes the good keyframes and good map points of `map` (culled ones are left out; links to
// them are not written) with the id counters and the calibration of `rig`. Atomic: the file is
// written to path + ".tmp", flushed to disk and renamed over `path`, so a crash never leaves a
// half-written map under `path`. Throws geoflow::Error naming the path when it cannot write.
// Byte-for-byte deterministic: saving a loaded map gives the file it was loaded from.
// `vocabulary` (map/map_vocabulary.h), when not kNone, is stored whole or as a reference, so
// that relocalizing into the map later needs no vocabulary named by the user.
void save_map(const std::string& path, const Map& map, const Rig& rig, const MapVocabulary& vocabulary = {});

// Reads a map written by save_map. Keyframe and point ids, previous/next links, observations in
// both directions, descriptors and point statistics are restored exactly (no recomputation), the
// IMU pre-integrations are re-integrated from their raw steps and checked against the saved
// deltas, and the map's next-id counters are restored so new ids never repeat saved ones. The
// map gets a copy of `rig`. Throws geoflow::InputError naming the file for: a missing or
// unreadable file, a file that is not a geoflow map, a newer format version, a truncated file,
// a checksum mismatch (naming the section), a rig whose fingerprint differs from the one the map
// was built with, and any inconsistent content.
std::unique_ptr<Map> load_map(const std::string& path, const Rig& rig);

// The same, with the vocabulary the file names (kNone when it names none). An embedded
// vocabulary is checked against its stored checksum.
struct LoadedMap {
  std::unique_ptr<Map> map;
  MapVocabulary vocabulary;
};
LoadedMap load_map_with_vocabulary(const std::string& path, const Rig& rig);

}  // namespace geoflow
