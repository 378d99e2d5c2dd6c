// Sub-pixel refinement of cross-camera matches: known disparities on a textured stereo pair, and
// the refusals (flat patch, unrelated images, a match too far off).
#include "mapping/match_refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "camera/camera_factory.h"

namespace geoflow {
namespace {

constexpr double kFocal = 500.0;
constexpr double kBaseline = 0.1;

cv::Mat texture(uint64_t seed) {
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat smooth;
  cv::GaussianBlur(noise, smooth, cv::Size(0, 0), 1.5);
  cv::Mat stretched;
  cv::normalize(smooth, stretched, 0, 255, cv::NORM_MINMAX);
  return stretched;
}

// Camera j sees camera i's fronto-parallel plane at `depth` shifted left by the disparity.
cv::Mat shifted(const cv::Mat& image, double disparity) {
  const cv::Mat A = (cv::Mat_<double>(2, 3) << 1, 0, -disparity, 0, 1, 0);
  cv::Mat out;
  cv::warpAffine(image, out, A, image.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

struct StereoPair {
  std::shared_ptr<CameraModel> model = make_camera_model("pinhole-radtan", 640, 480, {kFocal, kFocal, 320.0, 240.0}, {});
  // Camera j is kBaseline to the right of camera i: p_j = p_i - (b, 0, 0).
  SE3 T_cj_ci = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-kBaseline, 0.0, 0.0));
};

TEST(MatchRefinement, RecoversSubPixelDisparitiesOfARawIntegerMatch) {
  const StereoPair pair;
  const cv::Mat left = texture(7);
  for (double depth : {2.0, 7.3, 21.0}) {
    const double disparity = kFocal * kBaseline / depth;
    const cv::Mat right = shifted(left, disparity);
    for (const Eigen::Vector2d& uv_i : {Eigen::Vector2d(320.0, 240.0), Eigen::Vector2d(101.0, 377.0)}) {
      // The raw match sits on the integer grid, up to a pixel off; its range is what it implies.
      const Eigen::Vector2d raw(std::round(uv_i.x() - disparity) + 1.0, uv_i.y());
      const double raw_range = kFocal * kBaseline / (uv_i.x() - raw.x());
      const std::optional<Eigen::Vector2d> uv =
          refine_match(*pair.model, *pair.model, pair.T_cj_ci, left, right, 1.0, uv_i, raw, raw_range,
                       MatchRefinementOptions());
      ASSERT_TRUE(uv.has_value()) << "depth " << depth;
      EXPECT_NEAR(uv->x(), uv_i.x() - disparity, 0.05) << "depth " << depth;
      EXPECT_NEAR(uv->y(), uv_i.y(), 0.05) << "depth " << depth;
    }
  }
}

TEST(MatchRefinement, CoarseLevelKeypointsAreRefinedOnTheirPyramidLevel) {
  const StereoPair pair;
  const cv::Mat left = texture(11);
  const double disparity = 12.4;
  const cv::Mat right = shifted(left, disparity);
  // A keypoint of the 5th level (scale 1.2^4 = 2.07): its match may be 2-3 px off at full
  // resolution, about a pixel of its level.
  const double scale = 2.0736;
  cv::Mat left_level, right_level;
  const cv::Size size(static_cast<int>(std::lround(640 / scale)), static_cast<int>(std::lround(480 / scale)));
  cv::resize(left, left_level, size, 0, 0, cv::INTER_AREA);
  cv::resize(right, right_level, size, 0, 0, cv::INTER_AREA);
  const Eigen::Vector2d uv_i(400.0, 200.0);
  const Eigen::Vector2d raw(uv_i.x() - disparity - 2.6, uv_i.y() + 1.2);
  const std::optional<Eigen::Vector2d> uv = refine_match(*pair.model, *pair.model, pair.T_cj_ci, left_level, right_level,
                                                         scale, uv_i, raw, kFocal * kBaseline / disparity,
                                                         MatchRefinementOptions());
  ASSERT_TRUE(uv.has_value());
  // Sub-pixel on the level is a fraction of a full-resolution pixel.
  EXPECT_NEAR(uv->x(), uv_i.x() - disparity, 0.15);
  EXPECT_NEAR(uv->y(), uv_i.y(), 0.15);
}

TEST(MatchRefinement, RefusesFlatPatchesUnrelatedImagesAndFarMatches) {
  const StereoPair pair;
  const cv::Mat left = texture(3);
  const Eigen::Vector2d uv_i(320.0, 240.0);
  const Eigen::Vector2d raw(310.0, 240.0);
  const MatchRefinementOptions o;
  const cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(refine_match(*pair.model, *pair.model, pair.T_cj_ci, flat, flat, 1.0, uv_i, raw, 5.0, o));
  EXPECT_FALSE(refine_match(*pair.model, *pair.model, pair.T_cj_ci, left, texture(4), 1.0, uv_i, raw, 5.0, o));
  // The true match is 6 px from the raw one: beyond the 2 px a level-0 keypoint may move.
  EXPECT_FALSE(refine_match(*pair.model, *pair.model, pair.T_cj_ci, left, shifted(left, 16.0), 1.0, uv_i, raw, 5.0, o));
  // Not 8-bit gray: no refinement rather than a wrong one.
  cv::Mat colour;
  cv::cvtColor(left, colour, cv::COLOR_GRAY2BGR);
  EXPECT_FALSE(refine_match(*pair.model, *pair.model, pair.T_cj_ci, colour, colour, 1.0, uv_i, raw, 5.0, o));
}

}  // namespace
}  // namespace geoflow
