// Multi-session SLAM in the System: relocalization after a total blackout keeps a run in one
// map; session 2 of room-rig3-fisheye continues session 1's saved map (relocalized within its
// first second, extended, saved and loaded again, centimetre ATE in the map frame); a session
// that maps on its own first merges into the loaded map. Sequences and maps cached in the build.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "common/error.h"
#include "eval/evaluation.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "loop/loop_scene.h"
#include "map/map_io.h"
#include "system/rig_defaults.h"
#include "system/session2_sequence.h"
#include "system/sim_sequences.h"
#include "system/system.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

const char* const kPreset = "room-rig3-fisheye";

std::string vocabulary_file() {
  test::test_vocabulary();  // trains and caches it once
  return (test::loop_cache_dir() / "vocabulary_room101_k10_L5_v1.bin").string();
}

std::string session1_sequence() {
  test::SimSequenceRequest request;
  request.preset = kPreset;
  request.seconds = 15.0;
  return test::sim_sequence(request);
}

SystemConfig config_for(const Rig& rig, bool vocabulary = true) {
  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/sim_room_rig3_fisheye.yaml");
  config.dataset.format = "euroc";
  config.run.mode = "deterministic";
  if (vocabulary) config.loop.vocabulary = vocabulary_file();
  return adapt_config_to_rig(config, rig);
}

struct SessionRun {
  Trajectory trajectory;  // body poses in the (first) map's frame
  RunStats stats;
  std::size_t maps = 0;
  std::size_t first_map_keyframes = 0;
  std::size_t first_map_points = 0;
  std::size_t loaded_keyframes_kept = 0;  // keyframes of the loaded map still in it
  std::size_t new_keyframes = 0;          // keyframes made by this session in the first map
  Trajectory ground_truth;
};

// Runs the System over a dataset, optionally continuing a saved map and saving the first map at
// the end; `paced`: frames handed over at the sensor's rate (realtime mode, as geoflow run --pace).
SessionRun run_session(const std::string& dataset, const SystemConfig& config, const std::string& load,
                       const std::string& save, const SessionOptions& sessions = SessionOptions(),
                       const std::function<void(MultiFrame*)>& modify = nullptr, bool paced = false) {
  const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, DatasetReaderOptions());
  const SystemSensors sensors = sensors_from_reader(*reader);
  std::unique_ptr<Map> loaded;
  KeyFrameId first_new_id = 0;
  std::size_t loaded_count = 0;
  if (!load.empty()) {
    loaded = load_map(load, sensors.rig);
    first_new_id = loaded->next_keyframe_id();
    loaded_count = loaded->num_keyframes();
  }
  std::unique_ptr<System> system = loaded ? std::make_unique<System>(sensors, config, std::move(loaded), sessions)
                                          : std::make_unique<System>(sensors, config, sessions);
  MultiFrame frame;
  const auto wall_start = std::chrono::steady_clock::now();
  int64_t first_t_ns = -1;
  while (reader->next(&frame)) {
    if (first_t_ns < 0) first_t_ns = frame.t_ns;
    if (paced) std::this_thread::sleep_until(wall_start + std::chrono::nanoseconds(frame.t_ns - first_t_ns));
    if (modify) modify(&frame);
    system->process(frame);
  }
  system->finish();
  SessionRun run;
  run.trajectory = system->body_trajectory();
  run.stats = system->stats();
  run.maps = system->num_maps();
  run.ground_truth = reader->ground_truth();
  const Map& map = system->first_map();
  run.first_map_keyframes = map.num_keyframes();
  run.first_map_points = map.num_points();
  for (KeyFrameId id : map.keyframe_ids()) (id < first_new_id ? run.loaded_keyframes_kept : run.new_keyframes)++;
  if (load.empty()) run.loaded_keyframes_kept = 0;
  if (!save.empty()) save_map(save, map, sensors.rig);
  std::printf("%s", format_summary(run.stats).c_str());
  std::printf("maps %zu; first map %zu keyframes (%zu of %zu loaded kept, %zu new), %zu points\n", run.maps,
              run.first_map_keyframes, run.loaded_keyframes_kept, loaded_count, run.new_keyframes,
              run.first_map_points);
  return run;
}

fs::path cache_dir() {
  const fs::path dir = fs::path(GEOFLOW_BINARY_DIR) / "test_data" / "sessions";
  fs::create_directories(dir);
  return dir;
}

// Session 1 mapped (15 s) and saved, with the se3 alignment of its trajectory to the ground
// truth: the map frame in the world, for scoring later sessions without alignment.
struct Session1 {
  std::string map_path;
  SE3 T_gt_map;
  double ate_se3 = 0.0;
  std::size_t keyframes = 0;
};

const Session1& session1() {
  static const Session1* s = [] {
    auto* out = new Session1;
    const std::string dataset = session1_sequence();
    out->map_path = (cache_dir() / "session1_15s_seed1_x0.5_v1.map").string();
    const std::string traj_path = (cache_dir() / "session1_15s_seed1_x0.5_v1.tum").string();
    const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, DatasetReaderOptions());
    if (!fs::exists(out->map_path) || !fs::exists(traj_path)) {
      const std::string tmp = ".tmp" + std::to_string(::getpid());
      const SessionRun run = run_session(dataset, config_for(reader->rig()), "", out->map_path + tmp);
      EXPECT_EQ(run.maps, 1u);
      write_tum_trajectory(traj_path + tmp, run.trajectory);
      fs::rename(out->map_path + tmp, out->map_path);
      fs::rename(traj_path + tmp, traj_path);
    }
    const EvaluationReport report = evaluate_trajectory(read_tum_trajectory(traj_path), reader->ground_truth());
    out->T_gt_map = report.ate_se3.S_gt_est.T_target_source;
    out->ate_se3 = report.ate_se3.translation_m.rmse;
    out->keyframes = load_map(out->map_path, reader->rig())->num_keyframes();
    std::printf("session 1: ATE se3 %.4f m, %zu keyframes\n", out->ate_se3, out->keyframes);
    return out;
  }();
  return *s;
}

// ATE of a trajectory in the map frame against the ground truth, through session 1's alignment
// (no alignment of its own), and the 6-DoF / 7-DoF aligned figures.
struct MapFrameAte {
  double map_frame = -1.0;
  double se3 = -1.0;
  double sim3 = -1.0;
  double matched_fraction = 0.0;
};

MapFrameAte map_frame_ate(const Trajectory& trajectory, const Trajectory& ground_truth) {
  MapFrameAte out;
  if (trajectory.size() < 3) return out;
  const EvaluationReport aligned = evaluate_trajectory(trajectory, ground_truth);
  out.se3 = aligned.ate_se3.translation_m.rmse;
  out.sim3 = aligned.ate_sim3.translation_m.rmse;
  out.matched_fraction = aligned.matched_fraction;
  Trajectory in_gt = trajectory;
  for (StampedPose& p : in_gt) p.T_w_b = session1().T_gt_map * p.T_w_b;
  EvaluationOptions none;
  none.alignment = AlignmentMode::kNone;
  out.map_frame = evaluate_trajectory(in_gt, ground_truth, none).ate_none->translation_m.rmse;
  std::printf("ATE: map frame %.4f m, se3 %.4f m, sim3 %.4f m, %.0f %% of the frames matched\n", out.map_frame,
              out.se3, out.sim3, 100.0 * out.matched_fraction);
  return out;
}

TEST(Sessions, Session1MapIsGood) {
  const Session1& s = session1();
  EXPECT_LT(s.ate_se3, 0.03);
  EXPECT_GT(s.keyframes, 20u);
}

// Every camera black for 1.5 s of session 1 (rendered frames replaced by zeros).
std::function<void(MultiFrame*)> blackout(double from_s, double to_s) {
  auto t0 = std::make_shared<int64_t>(-1);
  return [t0, from_s, to_s](MultiFrame* f) {
    if (*t0 < 0) *t0 = f->t_ns;
    const double t = 1e-9 * static_cast<double>(f->t_ns - *t0);
    if (t < from_s || t >= to_s) return;
    for (cv::Mat& im : f->images) im = cv::Mat::zeros(im.size(), im.type());
  };
}

// Session 1 again, with every camera black from `from_s` to `to_s` (deterministic unless realtime,
// which is paced at the cameras' rate).
SessionRun session1_with_blackout(double from_s, double to_s, bool vocabulary = true, bool realtime = false,
                                  const SessionOptions& sessions = SessionOptions()) {
  const std::string dataset = session1_sequence();
  SystemConfig config = config_for(open_dataset("euroc", dataset, DatasetReaderOptions())->rig(), vocabulary);
  if (realtime) config.run.mode = "realtime";
  return run_session(dataset, config, "", "", sessions, blackout(from_s, to_s), realtime);
}

std::string session2_dataset() { return test::session2_sequence(kPreset, 10.0); }

// Session 2 continuing session 1's saved map (saving the extended map to `save` unless empty).
SessionRun session2_continuing_session1(const std::string& save, const SessionOptions& sessions = SessionOptions(),
                                        const std::function<void(MultiFrame*)>& modify = nullptr) {
  const std::string dataset = session2_dataset();
  const SystemConfig config = config_for(open_dataset("euroc", dataset, DatasetReaderOptions())->rig());
  return run_session(dataset, config, session1().map_path, save, sessions, modify);
}

// Black from 11.5 to 13 s: the IMU coasts for 1 s, then the rig comes back near its start
// (0.6 m, 20 deg from the first poses): the run relocalizes into its own map at once instead
// of starting a second map (which it does without a vocabulary).
TEST(Sessions, RelocalizationAfterABlackoutKeepsTheRunInOneMap) {
  const SessionRun run = session1_with_blackout(11.5, 13.0);
  EXPECT_EQ(run.maps, 1u);
  EXPECT_EQ(run.stats.maps, 1u);
  EXPECT_EQ(run.stats.tracking_losses, 1u);
  EXPECT_GE(run.stats.sessions.relocalization_successes, 1u);
  EXPECT_EQ(run.stats.sessions.merges, 0u);
  EXPECT_EQ(run.stats.keyframe_reasons.count("relocalization"), 1u);
  const MapFrameAte ate = map_frame_ate(run.trajectory, run.ground_truth);
  EXPECT_LT(ate.se3, 0.03);
  EXPECT_GE(ate.matched_fraction, 0.9);  // no poses between the end of the coasting and the relocalization
  const SessionRun without = session1_with_blackout(11.5, 13.0, false);
  EXPECT_EQ(without.maps, 2u);
  EXPECT_EQ(without.stats.sessions.relocalization_attempts, 0u);
}

// The same blackout in realtime mode, paced at the cameras' rate (local mapping on its own
// thread while the tracker relocalizes): the run still ends in one map, through relocalization
// or a merge. (Unpaced on 2 loaded cores the mapper falls behind and tracking is lost more.)
TEST(Sessions, RealtimeRunRejoinsItsMapAfterABlackout) {
  const SessionRun run = session1_with_blackout(11.5, 13.0, true, true);
  EXPECT_EQ(run.maps, 1u);
  EXPECT_GE(run.stats.sessions.relocalization_successes + run.stats.sessions.merges, 1u);
  map_frame_ate(run.trajectory, run.ground_truth);
}

// Black from 6 to 7.5 s, with no relocalization patience (--relocalization-patience 0): a second
// map starts at once; when a keyframe of it is verified against the first map, the two maps
// merge into one. (With the default patience of 10 frames the run has relocalized into the first
// map here since the tracker's anchor alignment; before, relocalization failed and it merged.)
TEST(Sessions, AMapStartedAfterALossMergesIntoTheFirst) {
  SessionOptions no_patience;
  no_patience.relocalization_patience_frames = 0;
  const SessionRun run = session1_with_blackout(6.0, 7.5, true, false, no_patience);
  EXPECT_EQ(run.stats.maps, 2u);
  EXPECT_EQ(run.stats.sessions.relocalization_successes, 0u);
  EXPECT_EQ(run.stats.sessions.merges, 1u);
  EXPECT_EQ(run.maps, 1u);
  const MapFrameAte ate = map_frame_ate(run.trajectory, run.ground_truth);
  EXPECT_LT(ate.se3, 0.04);
}

// Session 2 (another trajectory and light) continues session 1's map: relocalized within its
// first second, the map extended with its keyframes, poses in the map frame within 5 cm of the
// ground truth without any alignment; the extended map saves and loads again.
TEST(Sessions, Session2ContinuesTheLoadedMap) {
  const Session1& s1 = session1();
  const std::string extended = (cache_dir() / ("extended_" + std::to_string(::getpid()) + ".map")).string();
  const SessionRun run = session2_continuing_session1(extended);
  EXPECT_TRUE(run.stats.sessions.loaded_map);
  ASSERT_TRUE(run.stats.sessions.relocalized_into_loaded_map);
  EXPECT_LT(run.stats.sessions.first_relocalization_s, 1.0);
  EXPECT_EQ(run.maps, 1u);
  EXPECT_EQ(run.stats.sessions.merges, 0u);
  // Local mapping culls a few loaded keyframes that the new ones make redundant (69 of 81 kept).
  EXPECT_GE(run.loaded_keyframes_kept, s1.keyframes * 3 / 4);
  EXPECT_GT(run.new_keyframes, 5u);
  const MapFrameAte ate = map_frame_ate(run.trajectory, run.ground_truth);
  EXPECT_LT(ate.map_frame, 0.05);
  EXPECT_GE(ate.matched_fraction, 0.9);
  const std::unique_ptr<Map> again =
      load_map(extended, open_dataset("euroc", session2_dataset(), DatasetReaderOptions())->rig());
  EXPECT_EQ(again->num_keyframes(), run.first_map_keyframes);
  EXPECT_EQ(again->num_points(), run.first_map_points);
  fs::remove(extended);
}

// Session 2 with every camera black for its first second: nothing to relocalize with (black
// frames do not use up the patience), so it relocalizes into the loaded map at the first frame
// with images instead of mapping on its own.
TEST(Sessions, Session2BlackAtFirstRelocalizesWhenTheImagesCome) {
  const SessionRun run = session2_continuing_session1("", SessionOptions(), blackout(0.0, 1.0));
  ASSERT_TRUE(run.stats.sessions.relocalized_into_loaded_map);
  EXPECT_GE(run.stats.sessions.first_relocalization_s, 1.0);
  EXPECT_LT(run.stats.sessions.first_relocalization_s, 1.5);
  EXPECT_EQ(run.stats.maps, 1u);
  EXPECT_EQ(run.maps, 1u);
  const MapFrameAte ate = map_frame_ate(run.trajectory, run.ground_truth);
  EXPECT_LT(ate.map_frame, 0.05);
}

// The same session told not to wait for relocalization (patience 0): it maps on its own from
// its first frames, and once the map is gravity-aligned one of its keyframes is verified
// against the loaded map: the two merge, and the run ends in one map, in the loaded map's frame.
TEST(Sessions, ASessionMappingOnItsOwnMergesIntoTheLoadedMap) {
  const Session1& s1 = session1();
  SessionOptions at_once;
  at_once.relocalization_patience_frames = 0;
  const SessionRun run = session2_continuing_session1("", at_once);
  EXPECT_FALSE(run.stats.sessions.relocalized_into_loaded_map);
  EXPECT_EQ(run.stats.maps, 2u);  // the loaded one and the session's own
  EXPECT_EQ(run.stats.sessions.merges, 1u);
  EXPECT_EQ(run.maps, 1u);
  EXPECT_GE(run.loaded_keyframes_kept, s1.keyframes * 9 / 10);
  EXPECT_GT(run.new_keyframes, 5u);
  const MapFrameAte ate = map_frame_ate(run.trajectory, run.ground_truth);
  EXPECT_LT(ate.map_frame, 0.10);
}

}  // namespace
}  // namespace geoflow
