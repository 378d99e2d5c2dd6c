#include "map/map_io_rig.h"

#include <cmath>
#include <sstream>

namespace geoflow {
namespace map_io {
namespace {

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

bool same_quantised(double a, double b) { return std::llround(a * 1e9) == std::llround(b * 1e9); }

}  // namespace

std::vector<CameraRecord> rig_records(const Rig& rig) {
  std::vector<CameraRecord> out;
  for (std::size_t k = 0; k < rig.size(); ++k) {
    CameraRecord r;
    r.name = rig.camera(k).name;
    r.type = rig.model(k).type_name();
    r.width = rig.model(k).width();
    r.height = rig.model(k).height();
    r.intrinsics = rig.model(k).intrinsics();
    r.distortion = rig.model(k).distortion();
    r.q = rig.T_b_c(k).quaternion();
    r.t = rig.T_b_c(k).translation();
    out.push_back(std::move(r));
  }
  return out;
}

void write_rig(ByteWriter& out, const Rig& rig) {
  out.u32(static_cast<uint32_t>(rig.size()));
  for (const CameraRecord& r : rig_records(rig)) {
    out.string(r.name);
    out.string(r.type);
    out.i32(r.width);
    out.i32(r.height);
    out.u32(static_cast<uint32_t>(r.intrinsics.size()));
    for (double v : r.intrinsics) out.f64(v);
    out.u32(static_cast<uint32_t>(r.distortion.size()));
    for (double v : r.distortion) out.f64(v);
    for (int i = 0; i < 4; ++i) out.f64(r.q.coeffs()[i]);
    for (int i = 0; i < 3; ++i) out.f64(r.t(i));
  }
}

std::vector<CameraRecord> read_rig(ByteReader& in) {
  std::vector<CameraRecord> out(in.count(64, "rig cameras"));
  for (CameraRecord& r : out) {
    r.name = in.string(4096);
    r.type = in.string(4096);
    r.width = in.i32();
    r.height = in.i32();
    r.intrinsics.resize(in.count(8, "intrinsics"));
    for (double& v : r.intrinsics) v = in.f64();
    r.distortion.resize(in.count(8, "distortion coefficients"));
    for (double& v : r.distortion) v = in.f64();
    for (int i = 0; i < 4; ++i) r.q.coeffs()[i] = in.f64();
    for (int i = 0; i < 3; ++i) r.t(i) = in.f64();
  }
  return out;
}

std::string describe_cameras(const std::vector<CameraRecord>& cams) {
  std::string s = std::to_string(cams.size()) + (cams.size() == 1 ? " camera" : " cameras");
  for (std::size_t k = 0; k < cams.size(); ++k) {
    s += (k == 0 ? ": " : ", ") + cams[k].name + " " + cams[k].type + " " +
         std::to_string(cams[k].width) + "x" + std::to_string(cams[k].height);
  }
  return s;
}

std::string record_difference(const std::vector<CameraRecord>& file, const std::vector<CameraRecord>& rig) {
  if (file.size() != rig.size()) return "the number of cameras differs";
  auto values = [](const char* what, const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return std::string(what) + " have different lengths";
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!same_quantised(a[i], b[i])) {
        return std::string(what) + "[" + std::to_string(i) + "] is " + number(a[i]) + " in the map, " +
               number(b[i]) + " in the rig";
      }
    }
    return std::string();
  };
  for (std::size_t k = 0; k < file.size(); ++k) {
    const CameraRecord &a = file[k], &b = rig[k];
    const std::string cam = "camera " + std::to_string(k) + " (" + b.name + "): ";
    if (a.type != b.type) return cam + "model " + a.type + " in the map, " + b.type + " in the rig";
    if (a.width != b.width || a.height != b.height) return cam + "the image size differs";
    std::string d = values("intrinsics", a.intrinsics, b.intrinsics);
    if (d.empty()) d = values("distortion", a.distortion, b.distortion);
    if (!d.empty()) return cam + d;
    const Eigen::Matrix3d Ra = a.q.normalized().toRotationMatrix(), Rb = b.q.normalized().toRotationMatrix();
    for (int i = 0; i < 9; ++i) {
      if (!same_quantised(Ra.data()[i], Rb.data()[i])) return cam + "the rotation of T_b_c differs";
    }
    for (int i = 0; i < 3; ++i) {
      if (!same_quantised(a.t(i), b.t(i))) {
        return cam + "the translation of T_b_c differs (" + number(a.t(i)) + " vs " + number(b.t(i)) + ")";
      }
    }
  }
  return std::string();
}

std::string first_difference(const std::vector<CameraRecord>& file, const std::vector<CameraRecord>& rig) {
  const std::string d = record_difference(file, rig);
  return d.empty() ? "the calibration fingerprints differ" : d;
}

}  // namespace map_io
}  // namespace geoflow
