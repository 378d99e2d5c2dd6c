// Loop closure in the running System: off (with a warning) without a vocabulary, a bad
// vocabulary file is an input error, the stats JSON carries the loop counters, and a rendered
// room run with loop closure on queries every keyframe, accepts no false loop and keeps its
// accuracy, in deterministic and realtime mode; the corridor-loop-rig3 revisit is detected,
// verified at the right place and corrected (the accuracy target for it is not met and
// kept disabled: see its comment).
// The vocabulary (k = 10, L = 5) is trained on another corridor world (corridor_vocabulary.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "common/error.h"
#include "eval/evaluation.h"
#include "io/trajectory.h"
#include "sim/rig_presets.h"
#include "sim/sequence_presets.h"
#include "system/corridor_vocabulary.h"
#include "system/pipeline_runner.h"
#include "system/sim_sequences.h"

namespace geoflow {
namespace {

// The steps of test::run_pipeline with a config edited in code.
test::PipelineRun run_sequence(const std::string& dataset, const std::string& config_file, bool loop_closure,
                               const std::string& vocabulary, bool deterministic = true,
                               Trajectory* ground_truth = nullptr) {
  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/" + config_file);
  config.run.mode = deterministic ? "deterministic" : "realtime";
  config.loop.enabled = loop_closure;
  config.loop.vocabulary = vocabulary;
  std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, config.reader_options());
  SystemSensors sensors = sensors_from_reader(*reader);
  config = adapt_config_to_rig(config, sensors.rig);
  System system(sensors, config);
  MultiFrame frame;
  while (reader->next(&frame)) system.process(frame);
  system.finish();
  test::PipelineRun run;
  run.trajectory = system.body_trajectory();
  run.stats = system.stats();
  run.mode = system.setup().mode_name();
  run.report = evaluate_trajectory(run.trajectory, reader->ground_truth());
  if (ground_truth != nullptr) *ground_truth = reader->ground_truth();
  std::printf("loop closure %s: %s\n", loop_closure ? "on" : "off", test::describe_run(run).c_str());
  const LoopRunStats& l = run.stats.loop;
  std::printf("  loops: %zu queries, %zu detected, %zu accepted, %zu rejected; query median %.1f ms max %.1f ms, "
              "correction %.1f ms, global BA %.1f ms\n",
              l.queries, l.detected, l.accepted, l.rejected, l.query_ms.summary().median, l.query_ms.summary().max,
              l.correction_ms.summary().mean, l.global_ba_ms.summary().mean);
  return run;
}

SystemSensors rig3_sensors() {
  SystemSensors s;
  s.rig = make_rig3_fisheye();
  s.has_imu = true;
  return s;
}

TEST(LoopClosure, OffWithoutAVocabularyAndAnErrorForABadOne) {
  SystemConfig config = adapt_config_to_rig(default_system_config(), make_rig3_fisheye());
  config.loop.enabled = true;
  config.loop.vocabulary = "";
  {
    System system(rig3_sensors(), config);  // a warning, no failure
    EXPECT_FALSE(system.stats().loop.active);
  }
  config.loop.vocabulary = std::string(GEOFLOW_BINARY_DIR) + "/no_such_vocabulary.bin";
  EXPECT_THROW(System(rig3_sensors(), config), InputError);
  const std::string garbage = std::string(GEOFLOW_BINARY_DIR) + "/test_data/system/garbage_vocabulary.txt";
  std::ofstream(garbage) << "this is not a vocabulary\n";
  config.loop.vocabulary = garbage;
  EXPECT_THROW(System(rig3_sensors(), config), InputError);
  config.loop.vocabulary = test::corridor_vocabulary_file();
  {
    System system(rig3_sensors(), config);
    EXPECT_TRUE(system.stats().loop.active);
  }
  config.loop.enabled = false;
  System off(rig3_sensors(), config);
  EXPECT_FALSE(off.stats().loop.active);
}

TEST(LoopClosure, StatsJsonCarriesTheLoopCounters) {
  RunStats stats;
  stats.loop.active = true;
  stats.loop.queries = 12;
  stats.loop.detected = 3;
  stats.loop.accepted = 1;
  stats.loop.rejected = 2;
  stats.loop.query_ms.add(4.0);
  stats.loop.query_ms.add(6.0);
  stats.loop.correction_ms.add(20.0);
  stats.loop.global_ba_ms.add(300.0);
  stats.loop.closed.push_back({2000, 1000, 77, 0.25, SE3()});
  const nlohmann::json j = to_json(stats);
  EXPECT_TRUE(j["loop"]["active"].get<bool>());
  EXPECT_EQ(j["loop"]["queries"].get<int>(), 12);
  EXPECT_EQ(j["loop"]["detected"].get<int>(), 3);
  EXPECT_EQ(j["loop"]["accepted"].get<int>(), 1);
  EXPECT_EQ(j["loop"]["rejected"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(j["loop"]["query_ms"]["mean_ms"].get<double>(), 5.0);
  EXPECT_EQ(j["loop"]["correction_ms"]["count"].get<int>(), 1);
  EXPECT_DOUBLE_EQ(j["loop"]["global_ba_ms"]["total_ms"].get<double>(), 300.0);
  ASSERT_EQ(j["loop"]["closed"].size(), 1u);
  EXPECT_EQ(j["loop"]["closed"][0]["query_t_ns"].get<int64_t>(), 2000);
  EXPECT_EQ(j["loop"]["closed"][0]["candidate_t_ns"].get<int64_t>(), 1000);
  EXPECT_EQ(j["loop"]["closed"][0]["inliers"].get<int>(), 77);
  EXPECT_DOUBLE_EQ(j["loop"]["closed"][0]["correction_m"].get<double>(), 0.25);
  EXPECT_NE(format_summary(stats).find("loops: 12 queries"), std::string::npos);
}

// The ground-truth body pose nearest in time to t_ns.
SE3 pose_at(const Trajectory& truth, int64_t t_ns) {
  auto it = std::lower_bound(truth.begin(), truth.end(), t_ns,
                             [](const StampedPose& p, int64_t t) { return p.t_ns < t; });
  if (it == truth.end()) --it;
  return it->T_w_b;
}

// Every accepted loop of the run is a true one: the verified relative pose of its two keyframes
// agrees with ground truth within max_error_m and max_error_deg, and rests on at least
// min_inliers matches.
void expect_true_loops(const test::PipelineRun& run, const Trajectory& truth, double max_error_m,
                       double max_error_deg, int min_inliers) {
  ASSERT_EQ(run.stats.loop.closed.size(), run.stats.loop.accepted);
  for (const ClosedLoop& c : run.stats.loop.closed) {
    const SE3 truth_candidate_query = pose_at(truth, c.candidate_t_ns).inverse() * pose_at(truth, c.query_t_ns);
    const SE3 error = truth_candidate_query.inverse() * c.T_candidate_query;
    const double error_m = error.translation().norm();
    const double error_deg = Eigen::AngleAxisd(error.rotation()).angle() * 180.0 / 3.14159265358979323846;
    std::printf("loop: query at %.1f s, candidate at %.1f s, %.2f m apart, %d inliers, corrected %.2f m; "
                "relative pose error %.3f m %.2f deg\n",
                (c.query_t_ns - truth.front().t_ns) * 1e-9, (c.candidate_t_ns - truth.front().t_ns) * 1e-9,
                truth_candidate_query.translation().norm(), c.inliers, c.correction_m, error_m, error_deg);
    EXPECT_LT(error_m, max_error_m);
    EXPECT_LT(error_deg, max_error_deg);
    EXPECT_GE(c.inliers, min_inliers);
  }
}

// Every keyframe is queried but the first (empty database) and those resting after each loop.
void expect_every_keyframe_queried(const test::PipelineRun& run) {
  const std::size_t resting =
      run.stats.loop.accepted * static_cast<std::size_t>(default_system_config().loop.keyframes_after_loop);
  EXPECT_GE(run.stats.loop.queries + 1 + resting, run.stats.keyframes_created);
}

// The room is small and its trajectory comes back near its start: loop closure queries every
// keyframe, may close a loop on the first keyframes (measured: keyframe 69 on 1, 0.53 m apart,
// 116 inliers, 3 cm correction; realtime ones 1-1.7 m apart: the fisheyes see the same walls)
// but no false one, and keeps the accuracy.
TEST(LoopClosure, RoomRunQueriesEveryKeyframeWithoutFalseLoops) {
  Trajectory truth;
  const test::PipelineRun on = run_sequence(test::half_resolution_sequence("room-rig3-fisheye", 15), "sim_room_rig3_fisheye.yaml", true,
                                            test::corridor_vocabulary_file(), true, &truth);
  ASSERT_TRUE(on.report);
  EXPECT_TRUE(on.stats.loop.active);
  expect_every_keyframe_queried(on);
  expect_true_loops(on, truth, 0.1, 2.0, 30);
  EXPECT_EQ(on.stats.loop.query_ms.size(), on.stats.loop.queries);
  EXPECT_EQ(on.stats.loop.detected, on.stats.loop.accepted + on.stats.loop.rejected);
  EXPECT_LT(on.report->ate_se3.translation_m.rmse, 0.03);
}

// The same in realtime mode: the loop thread pauses local mapping for each query; nothing
// deadlocks and every keyframe is still queried by finish(). No accuracy bound: realtime runs
// depend on the machine's load (on the shared 2 cores, 4-6 cm with loop closure and 27 cm with
// two tracking losses without it, in one measurement each). The loops must still be at the right
// place, but within 30 cm: the verified pose is relative to a local map that realtime mapping
// may not have settled (2 of 12 unloaded runs here accepted a loop 13-21 cm off; a wrong place
// is metres off).
TEST(LoopClosure, RoomRunRealtimeQueriesEveryKeyframe) {
  Trajectory truth;
  const test::PipelineRun on = run_sequence(test::half_resolution_sequence("room-rig3-fisheye", 15), "sim_room_rig3_fisheye.yaml", true,
                                            test::corridor_vocabulary_file(), false, &truth);
  ASSERT_TRUE(on.report);
  EXPECT_FALSE(on.stats.deterministic);
  expect_every_keyframe_queried(on);
  expect_true_loops(on, truth, 0.3, 2.0, 30);
  EXPECT_EQ(on.stats.loop.query_ms.size(), on.stats.loop.queries);
}

// corridor-loop-rig3 (45 s, half resolution: a 40 s lap of the 76 m ring at 1.9 m/s, then 5 s past
// the start). Loop closure must find the revisit, verify it at the right place and lower the
// error; the lap's drift is along-track scale on the straights, which is what the closure has to
// remove (docs/loop_closure.md).
// Measured (one deterministic run each, bit-identical across machines): off 0.143 m; on 0.039 m
// with 2 loops, both at the revisit (flow only, without the tracker's anchor alignment: 0.168 /
// 0.051 m). ~2.5 min per run on 2 shared cores.
class CorridorLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string vocabulary = test::corridor_vocabulary_file();
    const std::string dataset = test::half_resolution_sequence("corridor-loop-rig3", 45);
    off_ = new test::PipelineRun(run_sequence(dataset, "sim_corridor_loop_rig3.yaml", false, vocabulary));
    truth_ = new Trajectory();
    on_ = new test::PipelineRun(run_sequence(dataset, "sim_corridor_loop_rig3.yaml", true, vocabulary, true, truth_));
  }
  static void TearDownTestSuite() {
    delete off_;
    delete on_;
    delete truth_;
  }
  static test::PipelineRun* off_;
  static test::PipelineRun* on_;
  static Trajectory* truth_;
};
test::PipelineRun* CorridorLoop::off_ = nullptr;
test::PipelineRun* CorridorLoop::on_ = nullptr;
Trajectory* CorridorLoop::truth_ = nullptr;

TEST_F(CorridorLoop, TheRevisitIsDetectedVerifiedAtTheRightPlaceAndCorrectedBelowFiveCentimetres) {
  ASSERT_TRUE(off_->report && on_->report);
  EXPECT_EQ(off_->stats.tracking_losses, 0u);
  EXPECT_EQ(on_->stats.tracking_losses, 0u);
  EXPECT_GT(off_->report->ate_se3.translation_m.rmse, 0.1);  // the lap drifted
  ASSERT_GE(on_->stats.loop.accepted, 1u);
  // No false loop: each query is in the revisit, its candidate at the same place of the lap.
  expect_true_loops(*on_, *truth_, 0.1, 2.0, 30);
  const int64_t lap_end = truth_->front().t_ns + static_cast<int64_t>(40e9);
  for (const ClosedLoop& c : on_->stats.loop.closed) {
    EXPECT_GT(c.query_t_ns, lap_end - static_cast<int64_t>(2e9));
  }
  // The target: at most half the error without (measured 0.27) and < 5 cm (measured
  // 3.9 cm; 7-DoF 3.9 cm, scale 0.9997). One test: ctest runs each test in its own process, and
  // the fixture's two runs take ~5 min.
  EXPECT_LT(on_->report->ate_se3.translation_m.rmse, 0.5 * off_->report->ate_se3.translation_m.rmse);
  EXPECT_LT(on_->report->ate_se3.translation_m.rmse, 0.05);
}

}  // namespace
}  // namespace geoflow
