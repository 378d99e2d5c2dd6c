// loop.adapt_vocabulary in the running System: room-rig3-fisheye (15 s) with every camera black
// from 11.5 to 13 s, deterministic. The vocabulary is retrained at doubling keyframe counts and
// swapped in; loop closure keeps closing only true loops, the relocalizer (which takes the new
// vocabulary) still brings the run back into its own map after the blackout, and the vocabulary
// the System hands to --save-map is the adapted one (retrained on the whole map on request).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "eval/evaluation.h"
#include "features/orb/vocabulary_io.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "loop/adapted_vocabulary.h"
#include "loop/place_recall.h"
#include "system/corridor_vocabulary.h"
#include "system/rig_defaults.h"
#include "system/sim_sequences.h"
#include "system/system.h"

namespace geoflow {
namespace {

struct RoomRun {
  RunStats stats;
  Trajectory truth;
  double ate = 0.0;
  std::size_t maps = 0;
};

// room-rig3-fisheye 15 s, deterministic, loop closure with the corridor vocabulary; every camera
// black from 11.5 to 13 s when `blackout`. `system` receives the finished System.
RoomRun run_room(bool adapt, bool blackout, std::unique_ptr<System>* finished = nullptr) {
  const std::string dataset = test::half_resolution_sequence("room-rig3-fisheye", 15);
  const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, DatasetReaderOptions());
  const SystemSensors sensors = sensors_from_reader(*reader);
  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/sim_room_rig3_fisheye.yaml");
  config.dataset.format = "euroc";
  config.run.mode = "deterministic";
  config.loop.enabled = true;
  config.loop.vocabulary = test::corridor_vocabulary_file();
  config.loop.adapt_vocabulary = adapt;
  config = adapt_config_to_rig(config, sensors.rig);
  auto system = std::make_unique<System>(sensors, config);
  MultiFrame frame;
  int64_t t0 = -1;
  while (reader->next(&frame)) {
    if (t0 < 0) t0 = frame.t_ns;
    const double t = 1e-9 * static_cast<double>(frame.t_ns - t0);
    if (blackout && t >= 11.5 && t < 13.0) {
      for (cv::Mat& im : frame.images) im = cv::Mat::zeros(im.size(), im.type());
    }
    system->process(frame);
  }
  system->finish();
  RoomRun run;
  run.stats = system->stats();
  run.truth = reader->ground_truth();
  run.ate = evaluate_trajectory(system->body_trajectory(), run.truth).ate_se3.translation_m.rmse;
  run.maps = system->num_maps();
  std::printf("room run (adapt %d, blackout %d): ATE se3 %.4f m, %zu loops accepted of %zu queries, %zu relocalizations, "
              "%zu maps\n",
              adapt, blackout, run.ate, run.stats.loop.accepted, run.stats.loop.queries,
              run.stats.sessions.relocalization_successes, run.maps);
  if (finished != nullptr) *finished = std::move(system);
  return run;
}

// Every accepted loop is a true one: the verified relative pose of query and candidate is
// within 10 cm and 2 deg of the ground truth's (the room's fisheyes see the same walls from
// 1-2 m apart, so a true loop need not be at the same spot).
void expect_true_loops(const RoomRun& run) {
  ASSERT_EQ(run.stats.loop.closed.size(), run.stats.loop.accepted);
  for (const ClosedLoop& c : run.stats.loop.closed) {
    SE3 q, k;
    ASSERT_TRUE(interpolate_pose(run.truth, c.query_t_ns, 20'000'000, &q));
    ASSERT_TRUE(interpolate_pose(run.truth, c.candidate_t_ns, 20'000'000, &k));
    const SE3 error = (k.inverse() * q).inverse() * c.T_candidate_query;
    const double error_deg = Eigen::AngleAxisd(error.quaternion()).angle() * 180.0 / M_PI;
    std::printf("  loop %.2f m apart: relative pose error %.3f m %.2f deg\n", (q.translation() - k.translation()).norm(),
                error.translation().norm(), error_deg);
    EXPECT_LT(error.translation().norm(), 0.1);
    EXPECT_LT(error_deg, 2.0);
  }
}

TEST(AdaptedVocabularyRun, RetrainsAtDoublingsAndStillRelocalizesAndClosesOnlyTrueLoops) {
  std::unique_ptr<System> system;
  const RoomRun run = run_room(true, true, &system);

  // Retrained at 16, 32, 64 ... good keyframes (or the first count past one, culling can skip it).
  const auto& a = run.stats.loop.adaptations;
  ASSERT_GE(a.size(), 2u);
  std::size_t due = 16;
  for (const VocabularyAdaptation& r : a) {
    std::printf("  retrained at %zu keyframes: %zu descriptors, L %d, %zu words, %.0f ms + %.0f ms re-index\n",
                r.keyframes, r.descriptors, r.levels, r.words, r.train_ms, r.reindex_ms);
    EXPECT_GE(r.keyframes, due);
    EXPECT_LT(r.keyframes, 2 * due);
    EXPECT_EQ(r.levels, adapted_vocabulary_levels(r.descriptors, VocabularyAdaptationOptions()));
    while (due <= r.keyframes) due *= 2;
  }
  const std::shared_ptr<const Vocabulary> adapted = system->vocabulary();
  ASSERT_TRUE(adapted);
  EXPECT_EQ(adapted->levels(), a.back().levels);
  EXPECT_EQ(adapted->num_words(), a.back().words);

  // The blackout: relocalized into the run's own map with the adapted vocabulary.
  EXPECT_EQ(system->num_maps(), 1u);
  EXPECT_EQ(run.stats.tracking_losses, 1u);
  EXPECT_GE(run.stats.sessions.relocalization_successes, 1u);
  expect_true_loops(run);
  EXPECT_LT(run.ate, 0.03);

  // Before --save-map: retrained on the whole map when it grew past the last retraining.
  const std::size_t keyframes = system->current_map().num_keyframes();
  EXPECT_EQ(system->adapt_vocabulary_to_map(), keyframes > a.back().keyframes);
  const RunStats after = system->stats();
  EXPECT_EQ(after.loop.adaptations.back().keyframes, keyframes);
  EXPECT_EQ(system->vocabulary()->num_words(), after.loop.adaptations.back().words);
  EXPECT_FALSE(system->adapt_vocabulary_to_map());  // nothing new to train on
}

// Without the blackout, the room run comes back near its start: with the fixed vocabulary it
// closes a loop there; with the adapted one it must too, and only true ones, at the same accuracy.
TEST(AdaptedVocabularyRun, RoomRunStillClosesItsLoop) {
  const RoomRun fixed = run_room(false, false);
  const RoomRun adapted = run_room(true, false);
  EXPECT_TRUE(fixed.stats.loop.adaptations.empty());
  EXPECT_GE(adapted.stats.loop.adaptations.size(), 2u);
  EXPECT_GE(fixed.stats.loop.accepted, 1u);
  EXPECT_GE(adapted.stats.loop.accepted, 1u);
  expect_true_loops(fixed);
  expect_true_loops(adapted);
  EXPECT_LT(adapted.ate, 0.03);
}

}  // namespace
}  // namespace geoflow
