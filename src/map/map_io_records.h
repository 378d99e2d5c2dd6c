// Encoding of the map file's records (used by map_io.cpp only): poses, descriptor matrices,
// global descriptors, feature sets, IMU pre-integrations, keyframes and map points.
#pragma once

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "geometry/se3.h"
#include "map/binary_stream.h"
#include "map/keyframe.h"
#include "map/map_point.h"

namespace geoflow {
namespace map_io {

// Quaternion x y z w, then translation. The quaternion written is the nearest one (a few ulps
// away at most) that SE3's constructor leaves unchanged, so loading rebuilds the written pose
// bit for bit and a load/save round trip gives identical bytes.
void write_se3(ByteWriter& out, const SE3& T);
SE3 read_se3(ByteReader& in, const char* what);

// i32 OpenCV type, i32 rows, i32 cols, then the rows' bytes (2-D matrices only).
void write_mat(ByteWriter& out, const cv::Mat& m, const char* what);
cv::Mat read_mat(ByteReader& in, const char* what);

// Hands out one-row matrices as rows of shared blocks, so loading 10^5 point descriptors does
// not make 10^5 small OpenCV allocations. Each row is an ordinary 1-row cv::Mat (a view that
// keeps its block alive); a point that later gets a new descriptor simply replaces it.
class RowArena {
 public:
  // The next row of a block of this type and width.
  cv::Mat row(int type, int cols);

 private:
  struct Block {
    cv::Mat rows;
    int used = 0;
  };
  std::map<std::pair<int, int>, Block> blocks_;  // by (type, cols)
};

void write_global_descriptor(ByteWriter& out, const GlobalDescriptor& g);
GlobalDescriptor read_global_descriptor(ByteReader& in);

void write_preintegration(ByteWriter& out, const PreintegratedImu& imu);
// Rebuilds it by re-integrating the raw steps (through add_samples when the time range is known,
// so the range is restored too) and checks the result against the saved deltas.
PreintegratedImu read_preintegration(ByteReader& in);

// `point_ids[c][i]` replaces the keyframe's own point_ids in the record (only links present in
// both directions are saved).
void write_keyframe(ByteWriter& out, const KeyFrame& kf,
                    const std::vector<std::vector<MapPointId>>& point_ids);
std::unique_ptr<KeyFrame> read_keyframe(ByteReader& in, std::size_t num_cameras);

void write_point(ByteWriter& out, const MapPoint& p,
                 const std::vector<PointObservation>& observations);
std::unique_ptr<MapPoint> read_point(ByteReader& in, RowArena& descriptors);

}  // namespace map_io
}  // namespace geoflow
