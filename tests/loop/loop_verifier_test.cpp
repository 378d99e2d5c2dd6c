// LoopVerifier input checks on a small hand-made map: unknown keyframes, a query whose camera
// count differs from the rig, untransformed relocalization frames, bad options, and a candidate
// without enough descriptor matches rejected with a reason and a time.
#include "loop/loop_verifier.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "common/error.h"
#include "features/orb/orb_frontend.h"
#include "sim/rig_presets.h"

namespace geoflow {
namespace {

struct SmallMap {
  Rig rig = make_rig3_fisheye();
  Map map;
  KeyFrameId a = kNoKeyFrame, b = kNoKeyFrame;
  SmallMap() {
    for (int n = 0; n < 2; ++n) {
      auto kf = std::make_unique<KeyFrame>();
      kf->cameras.resize(rig.size());
      (n == 0 ? a : b) = map.add_keyframe(std::move(kf));
    }
  }
};

TEST(LoopVerifier, RejectsBadInputCleanly) {
  SmallMap m;
  const OrbFrontend orb;
  const LoopVerifier verifier(orb, m.rig);
  EXPECT_THROW(verifier.verify_keyframe(m.map, 42, m.a), Error);
  EXPECT_THROW(verifier.verify_keyframe(m.map, m.b, 42), Error);
  EXPECT_THROW(verifier.verify_frame(m.map, std::vector<FeatureSet>(2), m.a), Error);  // 2 of 3 cameras
  std::vector<FeatureSet> untransformed(3);
  untransformed[1].keypoints.resize(1);
  untransformed[1].descriptors = cv::Mat::zeros(1, 32, CV_8U);
  EXPECT_THROW(verifier.verify_frame(m.map, untransformed, m.a), Error);
  LoopVerifierOptions bad;
  bad.min_inliers = 0;
  EXPECT_THROW(LoopVerifier(orb, m.rig, bad), Error);
  EXPECT_THROW(LoopVerifier(orb, Rig()), Error);

  // Featureless keyframes: nothing to match, a clean rejection.
  const LoopVerification v = verifier.verify_keyframe(m.map, m.b, m.a);
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.candidate, m.a);
  EXPECT_EQ(v.num_descriptor_matches, 0);
  EXPECT_FALSE(v.reason.empty());
  EXPECT_EQ(v.inliers_per_camera, std::vector<int>(3, 0));
  EXPECT_GE(v.seconds, 0.0);
  const LoopVerification f = verifier.verify_frame(m.map, std::vector<FeatureSet>(3), m.a);
  EXPECT_FALSE(f.accepted);
}

}  // namespace
}  // namespace geoflow
