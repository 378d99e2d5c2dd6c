// The data every feature front-end hands downstream, per camera image: keypoints, local
// descriptors (one row each), a global-descriptor slot, and the match/search request types.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

namespace geoflow {

// One detected keypoint. Pixel origin at the centre of the top-left pixel of the full-resolution
// image, whatever pyramid level the keypoint was found on.
struct Keypoint {
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
  int octave = 0;         // pyramid level it was detected on (0 = full resolution)
  float scale = 1.0f;     // scale_factor^octave: pixel noise and patch size grow with it
  float angle = -1.0f;    // orientation in degrees [0, 360) in image axes (y down); -1 = none
  float response = 0.0f;  // detector score; larger is stronger
};

// How descriptor rows are stored and compared.
enum class DescriptorKind {
  kBinary256,  // CV_8U, 32 bytes per row, Hamming distance (ORB)
  kFloat,      // CV_32F, any length per row, Euclidean distance (learned descriptors)
};

const char* descriptor_kind_name(DescriptorKind kind);

// Whole-image descriptor v_k for place recognition. extract() leaves it empty; the
// place-recognition module fills exactly one of the two forms.
struct GlobalDescriptor {
  // Sparse bag-of-words vector: vocabulary word id -> weight (ORB + vocabulary).
  std::map<uint32_t, double> bow;
  // Direct index for guided matching: vocabulary node id -> indices into FeatureSet::keypoints.
  std::map<uint32_t, std::vector<int>> bow_features;
  // Dense vector (learned global descriptor), L2-normalised by its producer.
  Eigen::VectorXf dense;

  bool empty() const { return bow.empty() && dense.size() == 0; }
  bool is_sparse() const { return !bow.empty(); }
  bool is_dense() const { return dense.size() > 0; }
  void clear() {
    bow.clear();
    bow_features.clear();
    dense.resize(0);
  }
};

// Features of one camera image.
struct FeatureSet {
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;  // descriptors.rows == keypoints.size()
  DescriptorKind kind = DescriptorKind::kBinary256;
  GlobalDescriptor global;
  int image_width = 0;  // size of the image the features came from
  int image_height = 0;
  int levels = 1;             // pyramid levels of the producer (1 = single scale)
  float scale_factor = 1.0f;  // scale between consecutive levels

  std::size_t size() const { return keypoints.size(); }
  bool empty() const { return keypoints.empty(); }
  void clear() {
    keypoints.clear();
    descriptors.release();
    global.clear();
  }
};

// A correspondence: query index (into the first set, or the window/query row) and train index.
struct Match {
  int query = -1;
  int train = -1;
  float distance = 0.0f;
};

// Brute-force matching between two feature sets.
struct MatchOptions {
  // Lowe's ratio test: accept when best < ratio * second best; <= 0 or >= 1 disables it.
  double ratio = 0.8;
  // Keep a match only when each side is the other's nearest neighbour.
  bool cross_check = true;
  // Reject matches whose distance exceeds this (descriptor units: bits for ORB).
  double max_distance = std::numeric_limits<double>::infinity();
  // ORB-SLAM's rotation check: keep matches in the 3 dominant bins of the angle-difference
  // histogram. Ignored when either side has no keypoint angles.
  bool check_orientation = false;
  int orientation_bins = 30;
};

// One guided-search request: find, among the train keypoints within `radius` pixels of
// `predicted_uv` and with octave in [min_octave, max_octave], the best match to one query row.
struct WindowQuery {
  Eigen::Vector2f predicted_uv = Eigen::Vector2f::Zero();
  float radius = 10.0f;
  int min_octave = 0;
  int max_octave = std::numeric_limits<int>::max();
};

struct WindowMatchOptions {
  // Ratio between the best and the second-best candidate inside the window; <= 0 or >= 1
  // disables it.
  double ratio = 0.9;
  double max_distance = std::numeric_limits<double>::infinity();
  // A train keypoint is given to at most one query (the closest in descriptor distance).
  bool unique_train = true;
};

}  // namespace geoflow
