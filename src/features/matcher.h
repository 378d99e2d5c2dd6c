// Descriptor distances and matching shared by every front-end: brute force with ratio test and
// cross-check, guided search in windows around predicted pixels, ORB-SLAM's rotation check.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "features/feature_types.h"
#include "features/keypoint_grid.h"

namespace geoflow {

// Number of differing bits between two byte strings of length `bytes`.
int hamming_distance(const uint8_t* a, const uint8_t* b, int bytes);

// Distance between two descriptor rows of the given kind: Hamming bits for kBinary256 (any
// multiple of 8 bytes works), Euclidean for kFloat. Throws Error on a type or length mismatch.
double descriptor_distance(DescriptorKind kind, const cv::Mat& a_row, const cv::Mat& b_row);

// Checks that `descriptors` suits `kind` (type, row length); throws Error naming `what` if not.
void check_descriptors(DescriptorKind kind, const cv::Mat& descriptors, const char* what);

// All pairwise distances, rows of `a` by rows of `b` (CV_32F, a.rows x b.rows).
cv::Mat distance_matrix(DescriptorKind kind, const cv::Mat& a, const cv::Mat& b);

// Brute-force matching of a.descriptors (query) against b.descriptors (train). The two sets
// must have the same DescriptorKind. Matches come sorted by query index.
std::vector<Match> match_brute_force(const FeatureSet& a, const FeatureSet& b,
                                     const MatchOptions& options);

// Guided search: query row i of `query_descriptors` is looked up only among the keypoints of
// `train` inside windows[i]. `grid` must index train.keypoints; pass nullptr to build one here.
// Returns at most one match per query, sorted by query index.
std::vector<Match> match_in_windows(DescriptorKind kind, const cv::Mat& query_descriptors,
                                    const std::vector<WindowQuery>& windows,
                                    const FeatureSet& train, const WindowMatchOptions& options,
                                    const KeypointGrid* grid = nullptr);

// Rotation consistency: histogram of (angle of b's keypoint - angle of a's keypoint) over the
// matches in `bins` bins; keeps the matches in the fullest bin and in the second and third
// fullest when they hold at least a tenth of the fullest. Matches whose keypoints have no
// angle (< 0) are kept unchanged when no keypoint has an angle, dropped otherwise.
std::vector<Match> filter_by_orientation(const FeatureSet& a, const FeatureSet& b,
                                         const std::vector<Match>& matches, int bins = 30);

}  // namespace geoflow
