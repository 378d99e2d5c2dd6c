#include "map/rig_fingerprint.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace geoflow {
namespace {

// Appends values to the canonical little-endian byte string that is hashed.
class CanonicalBytes {
 public:
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void text(const std::string& s) {
    u64(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  // Quantised to 1e-9; values that do not fit an int64 that way (or are not finite) are hashed
  // by their bits, tagged so they can never equal a quantised value.
  void real(double v) {
    const double scaled = v * 1e9;
    if (std::isfinite(scaled) && std::fabs(scaled) < 9.0e18) {
      bytes_.push_back(0);
      u64(static_cast<uint64_t>(static_cast<int64_t>(std::llround(scaled))));
    } else {
      bytes_.push_back(1);
      uint64_t bits;
      std::memcpy(&bits, &v, 8);
      u64(bits);
    }
  }
  void reals(const std::vector<double>& values) {
    u64(values.size());
    for (double v : values) real(v);
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

}  // namespace

uint64_t fnv1a64(const void* data, std::size_t size, uint64_t hash) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= p[i];
    hash *= 0x100000001b3ull;  // FNV-1a 64 prime
  }
  return hash;
}

uint64_t rig_fingerprint(const Rig& rig) {
  CanonicalBytes out;
  out.text("geoflow rig fingerprint v1");
  out.u64(rig.size());
  for (std::size_t k = 0; k < rig.size(); ++k) {
    const CameraModel& model = rig.model(k);
    out.text(model.type_name());
    out.u64(static_cast<uint64_t>(static_cast<int64_t>(model.width())));
    out.u64(static_cast<uint64_t>(static_cast<int64_t>(model.height())));
    out.reals(model.intrinsics());
    out.reals(model.distortion());
    // The rotation matrix, not the quaternion: q and -q are the same rotation.
    const Eigen::Matrix3d R = rig.T_b_c(k).rotation();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) out.real(R(r, c));
    }
    const Eigen::Vector3d& t = rig.T_b_c(k).translation();
    for (int i = 0; i < 3; ++i) out.real(t(i));
  }
  return fnv1a64(out.bytes().data(), out.bytes().size());
}

}  // namespace geoflow
