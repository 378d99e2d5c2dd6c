// ORB extraction: budget per image and per level, spatial spread, masks, determinism, the
// intensity-centroid orientation and agreement of the descriptors with OpenCV's ORB.
#include "features/orb/orb_extractor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>
#include <vector>

#include "common/error.h"
#include "features/feature_test_images.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

TEST(OrbExtractor, LevelBudgetsAreAGeometricSeriesSummingToTheBudget) {
  const OrbExtractor orb;
  const std::vector<int>& n = orb.level_budgets();
  ASSERT_EQ(n.size(), 8u);
  EXPECT_EQ(std::accumulate(n.begin(), n.end(), 0), 500);
  // n_0 = 500 (1 - 1/1.2) / (1 - 1.2^-8) = 108.6
  EXPECT_EQ(n[0], 109);
  for (std::size_t l = 1; l + 1 < n.size(); ++l) {
    EXPECT_NEAR(static_cast<double>(n[l]) / n[l - 1], 1.0 / 1.2, 0.02) << "level " << l;
  }
  EXPECT_FLOAT_EQ(orb.level_scales()[3], 1.2f * 1.2f * 1.2f);

  OrbOptions odd;
  odd.max_keypoints = 37;
  odd.levels = 5;
  odd.scale_factor = 1.5f;
  const OrbExtractor small(odd);
  EXPECT_EQ(std::accumulate(small.level_budgets().begin(), small.level_budgets().end(), 0), 37);
}

TEST(OrbExtractor, RejectsBadOptions) {
  OrbOptions o;
  o.max_keypoints = 0;
  EXPECT_THROW(OrbExtractor{o}, Error);
  o = OrbOptions();
  o.scale_factor = 1.0f;
  EXPECT_THROW(OrbExtractor{o}, Error);
  o = OrbOptions();
  o.levels = 0;
  EXPECT_THROW(OrbExtractor{o}, Error);
  o = OrbOptions();
  o.min_fast_threshold = 30;  // above fast_threshold
  EXPECT_THROW(OrbExtractor{o}, Error);
}

TEST(OrbExtractor, HonoursTheBudgetAndFillsItOnTexturedImages) {
  for (const cv::Size size : {cv::Size(752, 480), cv::Size(640, 480)}) {
    const cv::Mat image = test::make_textured_image(size.width, size.height, 11);
    const OrbFrontend orb;
    FeatureSet f;
    orb.extract(image, cv::Mat(), &f);
    EXPECT_LE(f.size(), 500u);
    EXPECT_GE(f.size(), 475u) << size;
    ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.size()));
    EXPECT_EQ(f.descriptors.cols, 32);
    EXPECT_EQ(f.descriptors.type(), CV_8UC1);
    EXPECT_EQ(f.kind, DescriptorKind::kBinary256);
    EXPECT_EQ(f.image_width, size.width);
    EXPECT_EQ(f.image_height, size.height);
    EXPECT_EQ(f.levels, 8);
    EXPECT_FLOAT_EQ(f.scale_factor, 1.2f);
    EXPECT_TRUE(f.global.empty());

    std::vector<int> per_level(8, 0);
    for (const Keypoint& kp : f.keypoints) {
      ASSERT_GE(kp.octave, 0);
      ASSERT_LT(kp.octave, 8);
      ++per_level[static_cast<std::size_t>(kp.octave)];
      EXPECT_FLOAT_EQ(kp.scale,
                      orb.extractor().level_scales()[static_cast<std::size_t>(kp.octave)]);
      EXPECT_GE(kp.angle, 0.0f);
      EXPECT_LT(kp.angle, 360.0f);
      EXPECT_GE(kp.response, 7.0f);
      // Never closer to the edge than the level's detection border.
      const float margin = OrbExtractor::kEdge * kp.scale - kp.scale;
      EXPECT_GE(kp.uv.x(), margin);
      EXPECT_GE(kp.uv.y(), margin);
      EXPECT_LE(kp.uv.x(), size.width - 1 - margin);
      EXPECT_LE(kp.uv.y(), size.height - 1 - margin);
    }
    // Every level is used; the finest has the most.
    for (int l = 0; l < 8; ++l)
      EXPECT_GT(per_level[static_cast<std::size_t>(l)], 0) << "level " << l;
    EXPECT_EQ(*std::max_element(per_level.begin(), per_level.end()), per_level[0]);
  }
}

TEST(OrbExtractor, SmallerBudgetsAndSingleLevel) {
  const cv::Mat image = test::make_textured_image(640, 480, 3);
  OrbOptions o;
  o.max_keypoints = 150;
  o.levels = 1;
  const OrbFrontend orb(o);
  FeatureSet f;
  orb.extract(image, cv::Mat(), &f);
  EXPECT_LE(f.size(), 150u);
  EXPECT_GE(f.size(), 140u);
  for (const Keypoint& kp : f.keypoints) {
    EXPECT_EQ(kp.octave, 0);
    EXPECT_FLOAT_EQ(kp.scale, 1.0f);
  }
}

TEST(OrbExtractor, SpreadsKeypointsOverTheImage) {
  const cv::Mat image = test::make_textured_image(752, 480, 5);
  const OrbFrontend orb;
  FeatureSet f;
  orb.extract(image, cv::Mat(), &f);
  // 8 x 6 grid over the image; every cell should hold keypoints.
  std::set<int> occupied;
  for (const Keypoint& kp : f.keypoints) {
    const int cx = std::clamp(static_cast<int>(kp.uv.x() / (752.0f / 8)), 0, 7);
    const int cy = std::clamp(static_cast<int>(kp.uv.y() / (480.0f / 6)), 0, 5);
    occupied.insert(cy * 8 + cx);
  }
  EXPECT_GT(occupied.size(), 0.8 * 48) << occupied.size() << " of 48 cells";
  // Level 0 alone (108 keypoints) is spread too: its keypoints are not bunched together.
  std::set<int> occupied0;
  for (const Keypoint& kp : f.keypoints) {
    if (kp.octave != 0) continue;
    occupied0.insert(static_cast<int>(kp.uv.y() / 80.0f) * 8 + static_cast<int>(kp.uv.x() / 94.0f));
  }
  EXPECT_GT(occupied0.size(), 0.8 * 48) << occupied0.size() << " of 48 cells at level 0";
}

TEST(OrbExtractor, RetriesALowerFastThresholdInLowContrastRegions) {
  // Left half: strong texture. Right half: the same texture at 1/8 of the contrast, below the
  // high FAST threshold almost everywhere. Without the lower threshold the right half stays
  // empty.
  cv::Mat image = test::make_textured_image(640, 480, 21);
  cv::Mat right = image(cv::Rect(320, 0, 320, 480));
  right.convertTo(right, CV_8U, 1.0 / 8.0, 112.0);
  OrbOptions high_only;
  high_only.min_fast_threshold = high_only.fast_threshold;
  FeatureSet with_retry, without;
  OrbFrontend().extract(image, cv::Mat(), &with_retry);
  OrbFrontend(high_only).extract(image, cv::Mat(), &without);
  auto count_right = [](const FeatureSet& f) {
    return std::count_if(f.keypoints.begin(), f.keypoints.end(),
                         [](const Keypoint& kp) { return kp.uv.x() > 340.0f; });
  };
  EXPECT_LT(count_right(without), 15);
  EXPECT_GT(count_right(with_retry), 100);
}

TEST(OrbExtractor, KeepsKeypointsInsideTheMask) {
  const cv::Mat image = test::make_textured_image(640, 480, 9);
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, cv::Point(320, 240), 200, cv::Scalar(255), cv::FILLED);
  const OrbFrontend orb;
  FeatureSet f;
  orb.extract(image, mask, &f);
  EXPECT_GE(f.size(), 450u);  // the budget moves into the valid disc
  for (const Keypoint& kp : f.keypoints) {
    const int u = static_cast<int>(std::lround(kp.uv.x())),
              v = static_cast<int>(std::lround(kp.uv.y()));
    ASSERT_NE(mask.at<uint8_t>(v, u), 0)
        << "keypoint at " << kp.uv.transpose() << " octave " << kp.octave;
    EXPECT_LE((kp.uv - Eigen::Vector2f(320, 240)).norm(), 201.0f);
  }
  // An all-zero mask gives no keypoints and a well-formed empty descriptor matrix.
  orb.extract(image, cv::Mat::zeros(480, 640, CV_8UC1), &f);
  EXPECT_TRUE(f.empty());
  EXPECT_EQ(f.descriptors.rows, 0);
}

TEST(OrbExtractor, IsDeterministic) {
  const cv::Mat image = test::make_textured_image(752, 480, 13);
  const OrbFrontend orb;
  FeatureSet a, b;
  orb.extract(image, cv::Mat(), &a);
  orb.extract(image.clone(), cv::Mat(), &b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].uv, b.keypoints[i].uv);
    EXPECT_EQ(a.keypoints[i].octave, b.keypoints[i].octave);
    EXPECT_EQ(a.keypoints[i].angle, b.keypoints[i].angle);
    EXPECT_EQ(a.keypoints[i].response, b.keypoints[i].response);
  }
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0.0);
  // Keypoints are unique.
  std::set<std::pair<float, float>> seen;
  for (const Keypoint& kp : a.keypoints) {
    EXPECT_TRUE(seen.insert({kp.uv.x(), kp.uv.y()}).second) << kp.uv.transpose();
  }
}

TEST(OrbExtractor, ConcurrentExtractionsFromOneFrontendAgree) {
  // One front-end serves several cameras from several threads.
  const OrbFrontend orb;
  const cv::Mat image_a = test::make_textured_image(640, 480, 31);
  const cv::Mat image_b = test::make_textured_image(752, 480, 32);
  FeatureSet serial_a, serial_b, parallel_a, parallel_b;
  orb.extract(image_a, cv::Mat(), &serial_a);
  orb.extract(image_b, cv::Mat(), &serial_b);
  std::thread ta([&] { orb.extract(image_a, cv::Mat(), &parallel_a); });
  std::thread tb([&] { orb.extract(image_b, cv::Mat(), &parallel_b); });
  ta.join();
  tb.join();
  ASSERT_EQ(parallel_a.size(), serial_a.size());
  ASSERT_EQ(parallel_b.size(), serial_b.size());
  EXPECT_EQ(cv::norm(parallel_a.descriptors, serial_a.descriptors, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(cv::norm(parallel_b.descriptors, serial_b.descriptors, cv::NORM_HAMMING), 0.0);
}

TEST(OrbExtractor, UnusedBudgetMovesToCoarserLevels) {
  // A strongly blurred image has few FAST corners at full resolution, where the blur spans many
  // pixels, and more on coarse levels, where it shrinks: the finest levels' unused budget is
  // spent there instead of being lost.
  cv::Mat image = test::make_textured_image(640, 480, 33, 300);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 4.0);
  image.convertTo(image, CV_8U, 0.6, 51.0);
  OrbOptions no_carry;
  no_carry.carry_unused_budget = false;
  FeatureSet with, without;
  OrbFrontend().extract(image, cv::Mat(), &with);
  OrbFrontend(no_carry).extract(image, cv::Mat(), &without);
  const OrbExtractor reference;
  auto reference_budget = [&](int l) {
    return reference.level_budgets()[static_cast<std::size_t>(l)];
  };
  std::vector<int> per_level(8, 0), per_level_carry(8, 0);
  for (const Keypoint& kp : without.keypoints) ++per_level[static_cast<std::size_t>(kp.octave)];
  for (const Keypoint& kp : with.keypoints) ++per_level_carry[static_cast<std::size_t>(kp.octave)];
  EXPECT_LE(with.size(), 500u);
  EXPECT_GE(with.size(), 480u);
  EXPECT_LT(without.size(), 400u);
  EXPECT_LT(per_level_carry[0], reference_budget(0));  // the finest level really ran short
  // Without carrying, no level exceeds its own budget.
  for (int l = 0; l < 8; ++l)
    EXPECT_LE(per_level[static_cast<std::size_t>(l)], reference_budget(l));
}

TEST(OrbExtractor, DescriptorsEqualOpenCvOrbAtTheFinestLevel) {
  const cv::Mat image = test::make_textured_image(640, 480, 17);
  const OrbFrontend orb;
  FeatureSet f;
  orb.extract(image, cv::Mat(), &f);
  std::vector<cv::KeyPoint> kps;
  std::vector<int> index;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Keypoint& kp = f.keypoints[i];
    // Away from the edge the reflected border plays no part.
    if (kp.octave != 0 || kp.uv.x() < 40 || kp.uv.y() < 40 || kp.uv.x() > 600 || kp.uv.y() > 440)
      continue;
    kps.emplace_back(cv::Point2f(kp.uv.x(), kp.uv.y()), 31.0f, kp.angle, kp.response, 0);
    index.push_back(static_cast<int>(i));
  }
  ASSERT_GT(kps.size(), 50u);
  cv::Mat reference;
  cv::ORB::create(500, 1.2f, 1)->compute(image, kps, reference);
  ASSERT_EQ(reference.rows, static_cast<int>(index.size()));
  for (std::size_t k = 0; k < index.size(); ++k) {
    EXPECT_EQ(
        cv::norm(reference.row(static_cast<int>(k)), f.descriptors.row(index[k]), cv::NORM_HAMMING),
        0.0)
        << "keypoint " << index[k];
  }
}

TEST(OrbExtractor, OrientationTurnsWithTheImage) {
  const cv::Mat image = test::make_textured_image(200, 160, 23);
  cv::Mat rotated;
  cv::rotate(image, rotated, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (H - 1 - y, x)
  int checked = 0;
  for (int y = 30; y < 130; y += 7) {
    for (int x = 30; x < 170; x += 9) {
      const float a = intensity_centroid_angle(image, x, y);
      const float b = intensity_centroid_angle(rotated, image.rows - 1 - y, x);
      float diff = b - a;
      if (diff < 0) diff += 360.0f;
      EXPECT_NEAR(diff, 90.0f, 1e-3f) << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  // A bright right half points along +u (0 deg), a bright lower half along +v (90 deg).
  cv::Mat step(64, 64, CV_8UC1, cv::Scalar(0));
  step(cv::Rect(32, 0, 32, 64)).setTo(200);
  EXPECT_NEAR(intensity_centroid_angle(step, 32, 32), 0.0f, 3.0f);
  cv::Mat step_down(64, 64, CV_8UC1, cv::Scalar(0));
  step_down(cv::Rect(0, 33, 64, 31)).setTo(200);
  EXPECT_NEAR(intensity_centroid_angle(step_down, 32, 32), 90.0f, 1e-3f);
}

TEST(OrbFrontend, RejectsBadInputsAndCopesWithTinyImages) {
  const OrbFrontend orb;
  FeatureSet f;
  EXPECT_THROW(orb.extract(cv::Mat(), cv::Mat(), &f), Error);
  EXPECT_THROW(orb.extract(cv::Mat(100, 100, CV_8UC3, cv::Scalar(0)), cv::Mat(), &f), Error);
  EXPECT_THROW(orb.extract(cv::Mat(100, 100, CV_16UC1, cv::Scalar(0)), cv::Mat(), &f), Error);
  EXPECT_THROW(
      orb.extract(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), cv::Mat(90, 100, CV_8UC1), &f), Error);
  EXPECT_THROW(orb.extract(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), cv::Mat(), nullptr), Error);

  orb.extract(test::make_textured_image(20, 20, 1), cv::Mat(), &f);  // smaller than the border
  EXPECT_TRUE(f.empty());
  orb.extract(test::make_textured_image(60, 40, 1), cv::Mat(), &f);
  EXPECT_EQ(f.descriptors.rows, static_cast<int>(f.size()));
  orb.extract(cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)), cv::Mat(), &f);  // no texture at all
  EXPECT_TRUE(f.empty());
  EXPECT_EQ(orb.name(), "orb");
  EXPECT_EQ(orb.max_keypoints(), 500);
  EXPECT_EQ(orb.distance_thresholds().strict, 50.0);
  EXPECT_EQ(orb.distance_thresholds().loose, 100.0);
}

TEST(OrbFrontend, ExtractsFromImageViews) {
  // A ROI (non-continuous rows) gives the same features as its compact copy.
  const cv::Mat big = test::make_textured_image(800, 600, 29);
  const cv::Mat view = big(cv::Rect(30, 40, 640, 480));
  const OrbFrontend orb;
  FeatureSet a, b;
  orb.extract(view, cv::Mat(), &a);
  orb.extract(view.clone(), cv::Mat(), &b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.keypoints[i].uv, b.keypoints[i].uv);
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0.0);
}

}  // namespace
}  // namespace geoflow
