#include "map/rig_fingerprint.h"

#include <gtest/gtest.h>

#include <string>

#include "camera/camera_factory.h"

namespace geoflow {
namespace {

SE3 extrinsics(double angle, double x) {
  return SE3(Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(0.3, -0.2, 0.9).normalized())),
             Eigen::Vector3d(x, -0.06, 0.01));
}

Rig stereo(double fx = 458.654, double k1 = -0.28340811, double angle = 1.5, double x = -0.0216,
           int width = 752) {
  Rig rig;
  rig.add_camera({"cam0", make_camera_model("pinhole-radtan", width, 480, {fx, 457.296, 367.215, 248.375},
                                            {k1, 0.07395907, 0.00019359, 1.76187114e-05}),
                  extrinsics(angle, x)});
  rig.add_camera({"cam1", make_camera_model("kannala-brandt", 640, 512, {300.1, 299.8, 320.2, 255.9},
                                            {0.01, -0.002, 0.0005, -0.0001}),
                  extrinsics(-1.4, 0.05)});
  return rig;
}

uint64_t fnv(const std::string& s) { return fnv1a64(s.data(), s.size()); }

TEST(Fnv1a64, KnownAnswers) {
  // Published FNV-1a 64-bit test vectors.
  EXPECT_EQ(fnv(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv("foobar"), 0x85944171f73967e8ull);
  // Continuing from a partial hash is the hash of the concatenation.
  EXPECT_EQ(fnv1a64("bar", 3, fnv("foo")), fnv("foobar"));
}

TEST(RigFingerprint, IsAFixedNumberForAFixedCalibration) {
  // The value is part of every saved map: it must not change between builds or platforms.
  // (If the canonical form is ever changed on purpose, the map format version must change too.)
  EXPECT_EQ(rig_fingerprint(stereo()), 0x7984b1773597e1dcull);
}

TEST(RigFingerprint, SameCalibrationSameFingerprint) {
  EXPECT_EQ(rig_fingerprint(stereo()), rig_fingerprint(stereo()));
  const Rig base = stereo();
  // Renaming cameras does not change the calibration.
  Rig renamed;
  for (const RigCamera& c : base.cameras()) renamed.add_camera({c.name + "_left", c.model, c.T_b_c});
  EXPECT_EQ(rig_fingerprint(renamed), rig_fingerprint(stereo()));
  // Values that differ below the 1e-9 quantum (a calibration written with ~15 digits and read
  // back) keep it; q and -q are the same rotation.
  EXPECT_EQ(rig_fingerprint(stereo(458.654 + 1e-13, -0.28340811 - 1e-14)), rig_fingerprint(stereo()));
  Rig flipped;
  for (const RigCamera& c : base.cameras()) {
    flipped.add_camera({c.name, c.model, SE3(Eigen::Quaterniond(-c.T_b_c.quaternion().coeffs()), c.T_b_c.translation())});
  }
  EXPECT_EQ(rig_fingerprint(flipped), rig_fingerprint(stereo()));
}

TEST(RigFingerprint, EveryCalibrationValueCounts) {
  const uint64_t base = rig_fingerprint(stereo());
  EXPECT_NE(rig_fingerprint(stereo(458.655)), base);                       // intrinsics
  EXPECT_NE(rig_fingerprint(stereo(458.654, -0.2834081)), base);           // distortion
  EXPECT_NE(rig_fingerprint(stereo(458.654, -0.28340811, 1.5 + 1e-6)), base);  // rotation
  EXPECT_NE(rig_fingerprint(stereo(458.654, -0.28340811, 1.5, -0.0217)), base);  // translation
  EXPECT_NE(rig_fingerprint(stereo(458.654, -0.28340811, 1.5, -0.0216, 751)), base);  // image size
  // The model type, the number of cameras and their order.
  Rig other_model;
  other_model.add_camera(stereo().camera(0));
  other_model.add_camera({"cam1", make_camera_model("pinhole-radtan", 640, 512, {300.1, 299.8, 320.2, 255.9},
                                                    {0.01, -0.002, 0.0005, -0.0001}),
                          stereo().T_b_c(1)});
  EXPECT_NE(rig_fingerprint(other_model), base);
  Rig mono;
  mono.add_camera(stereo().camera(0));
  EXPECT_NE(rig_fingerprint(mono), base);
  Rig swapped;
  swapped.add_camera(stereo().camera(1));
  swapped.add_camera(stereo().camera(0));
  EXPECT_NE(rig_fingerprint(swapped), base);
  EXPECT_NE(rig_fingerprint(Rig()), base);
}

}  // namespace
}  // namespace geoflow
