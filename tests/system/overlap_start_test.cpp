// Start-up at rest of rigs whose cameras overlap: metric from the very first frame, whether the
// overlap is a parallel stereo pair or the edges of cameras turned 90 deg from each other
// (issue 12, item 5). Rendered sequences at half resolution, cached in the build folder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "sim/sequence_presets.h"
#include "sim/trajectory.h"
#include "system/pipeline_runner.h"
#include "system/sim_sequences.h"

namespace geoflow {
namespace {

test::PipelineRun run_preset(const std::string& preset, double seconds) {
  test::PipelineRun r =
      test::run_pipeline(test::half_resolution_sequence(preset, seconds), test::PipelineRunOptions());
  std::printf("%s\n", test::describe_run(r).c_str());
  return r;
}

// Three 110 deg pinholes (front, left, right) overlapping only at their image edges, at rest for
// the first second (kHandheldStaticSeconds), then walking. Before the rotated-view matching and
// the epipolar search: 5-7 cross-camera points per frame (50 needed) and no pose until the
// motion initialisation at 2.0 s. Measured now (6 s, seed 1): 123 points at frame 0 (31
// descriptor matches, 92 by epipolar search), a pose for all 121 frames, ATE SE3 1.6 mm, Sim3
// scale 0.9990 (without lens distortion, 4 s: frame 0 too, ATE 1.0 mm).
TEST(OverlapStart, EdgeOverlappingPinholeRigStartsMetricAtRestAtTheFirstFrame) {
  const test::PipelineRun r = run_preset("room-rig3-pinhole", 6.0);
  EXPECT_EQ(r.mode, "3-camera-inertial");
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_EQ(r.trajectory.front().t_ns, kSimEpochNs) << "first pose "
                                                    << 1e-9 * static_cast<double>(r.trajectory.front().t_ns - kSimEpochNs)
                                                    << " s after the first frame";
  EXPECT_EQ(r.trajectory.size(), r.stats.frames);
  EXPECT_EQ(r.stats.tracking_losses, 0u);
  ASSERT_TRUE(r.report.has_value());
  // Metric: the scale of the best similarity alignment is 1 within 2 %, and the metric (SE3) ATE
  // is at the centimetre level.
  EXPECT_LT(std::abs(r.report->ate_sim3.S_gt_est.scale - 1.0), 0.02);
  EXPECT_LT(r.report->ate_se3.translation_m.rmse, 0.01);
}

// The parallel stereo pair still starts at frame 0 (its pair is near parallel: no rotated view).
// Measured (3 s): 61 poses of 61 frames, ATE SE3 0.7 mm, scale 1.0002.
TEST(OverlapStart, ParallelStereoStartsAtTheFirstFrame) {
  const test::PipelineRun r = run_preset("room-stereo", 3.0);
  ASSERT_FALSE(r.trajectory.empty());
  EXPECT_EQ(r.trajectory.front().t_ns, kSimEpochNs);
  EXPECT_EQ(r.trajectory.size(), r.stats.frames);
  ASSERT_TRUE(r.report.has_value());
  EXPECT_LT(std::abs(r.report->ate_sim3.S_gt_est.scale - 1.0), 0.02);
}

}  // namespace
}  // namespace geoflow
