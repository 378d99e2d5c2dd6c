// Matching ORB features across real and synthetic viewpoint changes with known ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "features/feature_test_images.h"
#include "features/matcher.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

struct MatchQuality {
  int matches = 0;
  int inliers = 0;
  double median_error = 0.0;
  double fraction() const { return matches > 0 ? static_cast<double>(inliers) / matches : 0.0; }
};

// Reprojection of each match's first keypoint through H against its second keypoint.
MatchQuality evaluate(const FeatureSet& a, const FeatureSet& b, const std::vector<Match>& matches,
                      const cv::Matx33d& H, double inlier_px) {
  MatchQuality q;
  std::vector<double> errors;
  for (const Match& m : matches) {
    const Eigen::Vector2f& pa = a.keypoints[static_cast<std::size_t>(m.query)].uv;
    const Eigen::Vector2f& pb = b.keypoints[static_cast<std::size_t>(m.train)].uv;
    const cv::Point2d predicted = test::apply_homography(H, cv::Point2d(pa.x(), pa.y()));
    const double e = std::hypot(predicted.x - pb.x(), predicted.y - pb.y());
    errors.push_back(e);
    if (e < inlier_px) ++q.inliers;
  }
  q.matches = static_cast<int>(matches.size());
  if (!errors.empty()) {
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    q.median_error = errors[errors.size() / 2];
  }
  return q;
}

// Extracts both images with `orb` and matches a -> b with `options`.
struct Extracted {
  FeatureSet a, b;
  std::vector<Match> matches;
};

Extracted extract_and_match(const FeatureFrontend& orb, const cv::Mat& image_a,
                            const cv::Mat& image_b, const MatchOptions& options) {
  Extracted e;
  orb.extract(image_a, cv::Mat(), &e.a);
  orb.extract(image_b, cv::Mat(), &e.b);
  e.matches = orb.match(e.a, e.b, options);
  return e;
}

bool load_graf_or_skip(cv::Mat* graf1, cv::Mat* graf3, cv::Matx33d* H13) {
  return test::load_graf_pair(graf1, graf3, H13);
}

#define GEOFLOW_LOAD_GRAF(graf1, graf3, H13)                                                       \
  if (!load_graf_or_skip(&graf1, &graf3, &H13)) {                                                  \
    GTEST_SKIP() << "graf1.png/graf3.png/H1to3p.xml not found under " << test::opencv_doc_data("") \
                 << " (install the Debian package opencv-doc)";                                    \
  }

TEST(OrbMatching, GrafViewpointChangeAgreesWithGroundTruthHomography) {
  cv::Mat graf1, graf3;
  cv::Matx33d H13;
  GEOFLOW_LOAD_GRAF(graf1, graf3, H13);
  // graf1 -> graf3: about 40 deg of out-of-plane rotation of a painted wall (800x640).
  MatchOptions options;  // ratio 0.8 and cross-check
  const Extracted e = extract_and_match(OrbFrontend(), graf1, graf3, options);
  EXPECT_EQ(e.a.size(), 500u);
  EXPECT_EQ(e.b.size(), 500u);
  const MatchQuality q = evaluate(e.a, e.b, e.matches, H13, 3.0);
  std::printf("graf 500: %d matches, %d inliers (%.2f), median error %.2f px\n", q.matches,
              q.inliers, q.fraction(), q.median_error);
  EXPECT_GE(q.matches, 30);
  EXPECT_GT(q.fraction(), 0.6);
  EXPECT_LT(q.median_error, 2.5);
}

TEST(OrbMatching, GrafWithLargerBudgetAndRotationCheck) {
  cv::Mat graf1, graf3;
  cv::Matx33d H13;
  GEOFLOW_LOAD_GRAF(graf1, graf3, H13);
  OrbOptions o;
  o.max_keypoints = 1000;
  const OrbFrontend orb(o);
  MatchOptions options;
  const Extracted plain = extract_and_match(orb, graf1, graf3, options);
  const MatchQuality q = evaluate(plain.a, plain.b, plain.matches, H13, 3.0);
  options.check_orientation = true;
  const std::vector<Match> rotated = orb.match(plain.a, plain.b, options);
  const MatchQuality qr = evaluate(plain.a, plain.b, rotated, H13, 3.0);
  std::printf("graf 1000: %d matches, %d inliers (%.2f); with rotation check %d, %d (%.2f)\n",
              q.matches, q.inliers, q.fraction(), qr.matches, qr.inliers, qr.fraction());
  EXPECT_GE(q.inliers, 50);
  EXPECT_GT(q.fraction(), 0.55);
  // The rotation check removes outliers and (almost) no inliers.
  EXPECT_LT(qr.matches, q.matches);
  EXPECT_GE(qr.inliers, q.inliers - 3);
  EXPECT_GT(qr.fraction(), 0.7);
}

// image warped by a rotation of `angle_deg` and a scale about the image centre, and the warp.
cv::Mat warp_about_centre(const cv::Mat& image, double angle_deg, double scale, cv::Matx33d* H) {
  const cv::Point2f centre(0.5f * (image.cols - 1), 0.5f * (image.rows - 1));
  const cv::Mat A = cv::getRotationMatrix2D(centre, angle_deg, scale);
  cv::Mat warped;
  cv::warpAffine(image, warped, A, image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(128));
  *H = cv::Matx33d::eye();
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 3; ++c) (*H)(r, c) = A.at<double>(r, c);
  }
  return warped;
}

TEST(OrbMatching, SyntheticRotationAndScaleAgreeWithTheWarp) {
  const cv::Mat image = test::make_textured_image(640, 480, 7);
  const OrbFrontend orb;
  struct Case {
    double angle, scale;
  };
  for (const Case c : {Case{30.0, 1.2}, Case{90.0, 1.0}, Case{-45.0, 0.8}, Case{0.0, 1.44}}) {
    cv::Matx33d H;
    const cv::Mat warped = warp_about_centre(image, c.angle, c.scale, &H);
    const Extracted e = extract_and_match(orb, image, warped, MatchOptions());
    const MatchQuality q = evaluate(e.a, e.b, e.matches, H, 3.0);
    SCOPED_TRACE(::testing::Message() << "rotation " << c.angle << " deg, scale " << c.scale);
    EXPECT_GE(q.matches, 80);
    EXPECT_GT(q.fraction(), 0.85);
    EXPECT_LT(q.median_error, 1.5);
    // No systematic offset: the pyramid-to-full-resolution mapping is centred.
    Eigen::Vector2d bias = Eigen::Vector2d::Zero();
    int n = 0;
    for (const Match& m : e.matches) {
      const Eigen::Vector2f& pa = e.a.keypoints[static_cast<std::size_t>(m.query)].uv;
      const Eigen::Vector2f& pb = e.b.keypoints[static_cast<std::size_t>(m.train)].uv;
      const cv::Point2d p = test::apply_homography(H, cv::Point2d(pa.x(), pa.y()));
      const Eigen::Vector2d d(pb.x() - p.x, pb.y() - p.y);
      if (d.norm() < 3.0) {
        bias += d;
        ++n;
      }
    }
    EXPECT_LT((bias / n).norm(), 0.3);
  }
}

TEST(OrbMatching, RotationCheckKeepsTheWarpsRotation) {
  const cv::Mat image = test::make_textured_image(640, 480, 8);
  cv::Matx33d H;
  const cv::Mat warped = warp_about_centre(image, 30.0, 1.0, &H);
  const OrbFrontend orb;
  MatchOptions options;
  options.ratio = 0.95;  // let outliers through for the check to remove
  options.cross_check = false;
  const Extracted e = extract_and_match(orb, image, warped, options);
  options.check_orientation = true;
  const std::vector<Match> kept = orb.match(e.a, e.b, options);
  const MatchQuality before = evaluate(e.a, e.b, e.matches, H, 3.0);
  const MatchQuality after = evaluate(e.a, e.b, kept, H, 3.0);
  EXPECT_GT(after.fraction(), before.fraction());
  EXPECT_GE(after.inliers, before.inliers * 85 / 100);
  // getRotationMatrix2D turns the image counter-clockwise on screen: keypoint angles (y down)
  // drop by 30 deg. Most kept matches show that difference.
  int near_minus_30 = 0;
  for (const Match& m : kept) {
    float d = e.b.keypoints[static_cast<std::size_t>(m.train)].angle -
              e.a.keypoints[static_cast<std::size_t>(m.query)].angle;
    d = std::fmod(d + 720.0f, 360.0f);
    if (std::abs(d - 330.0f) < 15.0f) ++near_minus_30;
  }
  EXPECT_GT(near_minus_30, static_cast<int>(0.8 * kept.size()));
}

TEST(OrbMatching, GuidedSearchAroundPredictedPixels) {
  // Search by projection: each keypoint of image a predicts where it lands in b through the
  // (slightly wrong) warp and is matched only inside a 10 px window there.
  const cv::Mat image = test::make_textured_image(752, 480, 15);
  cv::Matx33d H;
  const cv::Mat warped = warp_about_centre(image, 10.0, 1.1, &H);
  const OrbFrontend orb;
  FeatureSet a, b;
  orb.extract(image, cv::Mat(), &a);
  orb.extract(warped, cv::Mat(), &b);
  std::vector<WindowQuery> windows;
  for (const Keypoint& kp : a.keypoints) {
    const cv::Point2d p = test::apply_homography(H, cv::Point2d(kp.uv.x(), kp.uv.y()));
    WindowQuery w;
    w.predicted_uv =
        Eigen::Vector2f(static_cast<float>(p.x) + 2.5f, static_cast<float>(p.y) - 2.0f);
    w.radius = 10.0f;
    windows.push_back(w);
  }
  WindowMatchOptions options;
  options.max_distance = orb.distance_thresholds().loose;
  const std::vector<Match> m = orb.match_in_windows(a.descriptors, windows, b, options);
  const MatchQuality q = evaluate(a, b, m, H, 3.0);
  std::printf("guided: %d matches, %d inliers; brute force %d inliers\n", q.matches, q.inliers,
              evaluate(a, b, orb.match(a, b, MatchOptions()), H, 3.0).inliers);
  EXPECT_GE(q.matches, 150);
  EXPECT_GT(q.fraction(), 0.9);
  // Guided search finds more correct matches than brute force with the same descriptors.
  const MatchQuality bf = evaluate(a, b, orb.match(a, b, MatchOptions()), H, 3.0);
  EXPECT_GT(q.inliers, bf.inliers);
}

}  // namespace
}  // namespace geoflow
