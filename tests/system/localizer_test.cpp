// Localization mode on a saved map: session 1 of room-rig3-fisheye (half resolution, 15 s) is
// mapped by the System and saved; session 2 (same world, another trajectory and light) is
// relocalized within its first second and tracked on the map with centimetre ATE, also with
// camera 0 black at the start, where camera-0 retrieval cannot relocalize. Everything cached
// under GEOFLOW_BINARY_DIR/test_data.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "common/error.h"
#include "eval/evaluation.h"
#include "features/orb/orb_frontend.h"
#include "features/valid_mask.h"
#include "io/config.h"
#include "io/dataset_reader.h"
#include "io/trajectory.h"
#include "loop/loop_scene.h"
#include "map/map_io.h"
#include "sim/render_sequence.h"
#include "sim/sequence_presets.h"
#include "system/localizer.h"
#include "system/rig_defaults.h"
#include "system/session2_sequence.h"
#include "system/sim_sequences.h"
#include "system/system.h"

namespace geoflow {
namespace {

namespace fs = std::filesystem;

const char* const kPreset = "room-rig3-fisheye";
constexpr double kSession2Seconds = 10.0;

fs::path cache_dir() {
  const fs::path dir = fs::path(GEOFLOW_BINARY_DIR) / "test_data" / "localize";
  fs::create_directories(dir);
  return dir;
}

// Session 2 of the preset (seed 1, half resolution), rendered once into the cache.
std::string session2_sequence() { return test::session2_sequence(kPreset, kSession2Seconds); }

// The rig of the mapped dataset (session 1).
const Rig* map_rig() {
  static const Rig* rig = [] {
    test::SimSequenceRequest request;
    request.preset = kPreset;
    request.seconds = 15.0;
    return new Rig(open_dataset("euroc", test::sim_sequence(request), DatasetReaderOptions())->rig());
  }();
  return rig;
}

SystemConfig config_for(const Rig& rig) {
  SystemConfig config = load_system_config(std::string(GEOFLOW_SOURCE_DIR) + "/configs/sim_room_rig3_fisheye.yaml");
  config.dataset.format = "euroc";
  config.run.mode = "deterministic";
  return adapt_config_to_rig(config, rig);
}

// Session 1 mapped by the System (deterministic) and saved with its trajectory; cached.
struct Session1 {
  std::string map_path;
  Trajectory trajectory;  // body poses in the map frame
  Trajectory ground_truth;
  SE3 T_gt_map;  // the se3 alignment of the trajectory to the ground truth
  double ate_se3 = 0.0;
};

const Session1& session1() {
  static const Session1* s = [] {
    auto* out = new Session1;
    test::SimSequenceRequest request;
    request.preset = kPreset;
    request.seconds = 15.0;
    const std::string dataset = test::sim_sequence(request);
    const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", dataset, DatasetReaderOptions());
    out->ground_truth = reader->ground_truth();
    out->map_path = (cache_dir() / "room-rig3-fisheye_15s_seed1_x0.5_v1.map").string();
    const std::string traj_path = (cache_dir() / "room-rig3-fisheye_15s_seed1_x0.5_v1.tum").string();
    if (!fs::exists(out->map_path) || !fs::exists(traj_path)) {
      const SystemSensors sensors = sensors_from_reader(*reader);
      System system(sensors, config_for(sensors.rig));
      MultiFrame frame;
      while (reader->next(&frame)) system.process(frame);
      system.finish();
      EXPECT_EQ(system.num_maps(), 1u);
      const std::string tmp = ".tmp" + std::to_string(::getpid());
      save_map(out->map_path + tmp, system.current_map(), sensors.rig);
      write_tum_trajectory(traj_path + tmp, system.body_trajectory());
      fs::rename(out->map_path + tmp, out->map_path);
      fs::rename(traj_path + tmp, traj_path);
    }
    out->trajectory = read_tum_trajectory(traj_path);
    const EvaluationReport report = evaluate_trajectory(out->trajectory, out->ground_truth);
    out->T_gt_map = report.ate_se3.S_gt_est.T_target_source;
    out->ate_se3 = report.ate_se3.translation_m.rmse;
    return out;
  }();
  return *s;
}

struct LocalizeRun {
  LocalizationStats stats;
  Trajectory trajectory;  // map frame
  std::optional<EvaluationReport> aligned;  // se3 / sim3 alignment to the ground truth
  double ate_map_frame = -1.0;  // with session 1's alignment of the map to the ground truth
  std::size_t frames = 0;
  bool map_unchanged = false;
  std::optional<LocalizedFrame> first_relocalized;
};

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

LocalizeRun localize(PlaceRetrieval retrieval, const std::function<void(MultiFrame*)>& modify,
                     std::size_t max_frames = 0) {
  const Session1& s1 = session1();
  const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", session2_sequence(), DatasetReaderOptions());
  const SystemSensors sensors = sensors_from_reader(*reader);
  const SystemConfig config = config_for(sensors.rig);
  std::unique_ptr<Map> map = load_map(s1.map_path, sensors.rig);
  const Vocabulary& vocabulary = test::test_vocabulary();
  LocalizerOptions options;
  options.relocalization.retrieval = retrieval;
  options.relocalization.verifier.min_inliers = config.loop.min_inliers;
  options.search_radius_px = config.tracking.search_radius_px;
  options.wide_search_radius_px = 2.0 * config.tracking.search_radius_px;
  options.min_tracked_inliers = config.tracking.min_tracked_total;
  options.ba.max_solver_time_s = 1e9;  // no wall-clock cap: results independent of the load
  options.relocalization.verifier.ba.max_solver_time_s = 1e9;
  compute_place_descriptors(map.get(), vocabulary, relocalizer_levels_up(options.relocalization, vocabulary));
  OrbOptions orb;
  orb.max_keypoints = config.features.max_keypoints_per_camera;
  orb.levels = config.features.pyramid_levels;
  orb.scale_factor = static_cast<float>(config.features.scale_factor);
  orb.fast_threshold = config.features.fast_threshold;
  orb.min_fast_threshold = config.features.min_fast_threshold;
  orb.cell_size = config.features.grid_cell_px;
  const OrbFrontend frontend(orb);
  const std::string before = (cache_dir() / ("before_" + std::to_string(::getpid()) + ".map")).string();
  save_map(before, *map, sensors.rig);
  Localizer localizer(*map, sensors.rig, frontend, vocabulary, options, sensors.imu_noise);
  LocalizeRun run;
  MultiFrame frame;
  while ((max_frames == 0 || run.frames < max_frames) && reader->next(&frame)) {
    if (modify) modify(&frame);
    const LocalizedFrame f = localizer.process(frame);
    if (f.status == "relocalized" && !run.first_relocalized) run.first_relocalized = f;
    ++run.frames;
  }
  // The map is never modified: saved again, it is the same file byte for byte.
  const std::string after = (cache_dir() / ("after_" + std::to_string(::getpid()) + ".map")).string();
  save_map(after, *map, sensors.rig);
  run.map_unchanged = file_bytes(before) == file_bytes(after);
  fs::remove(before);
  fs::remove(after);
  run.stats = localizer.stats();
  run.trajectory = localizer.trajectory();
  if (run.trajectory.size() >= 3) {
    run.aligned = evaluate_trajectory(run.trajectory, reader->ground_truth());
    Trajectory in_gt = run.trajectory;
    for (StampedPose& p : in_gt) p.T_w_b = s1.T_gt_map * p.T_w_b;
    EvaluationOptions none;
    none.alignment = AlignmentMode::kNone;
    run.ate_map_frame = evaluate_trajectory(in_gt, reader->ground_truth(), none).ate_none->translation_m.rmse;
  }
  std::printf("%s", format_localization_summary(run.stats).c_str());
  if (run.aligned) {
    std::printf("ATE: map frame (session 1's alignment) %.4f m, se3 %.4f m, sim3 %.4f m (scale %.4f); "
                "relocalization %.1f ms mean over %zu attempts\n",
                run.ate_map_frame, run.aligned->ate_se3.translation_m.rmse, run.aligned->ate_sim3.translation_m.rmse,
                run.aligned->ate_sim3.S_gt_est.scale, run.stats.attempt_ms.summary().mean,
                run.stats.relocalization_attempts);
  }
  return run;
}

TEST(Localizer, Session1MapIsGood) {
  const Session1& s = session1();
  std::printf("session 1: %zu poses, ATE se3 %.4f m\n", s.trajectory.size(), s.ate_se3);
  EXPECT_LT(s.ate_se3, 0.03);
}

TEST(Localizer, Session2RelocalizesWithinASecondAndTracksWithCentimetreAte) {
  const LocalizeRun r = localize(PlaceRetrieval::kUnified, nullptr);
  ASSERT_TRUE(r.stats.relocalized);
  EXPECT_LT(r.stats.first_relocalization_sequence_s, 1.0);
  // Every later frame is localized.
  EXPECT_GE(r.stats.frames_localized + r.stats.first_relocalization_frame + 5, r.frames);
  EXPECT_EQ(r.trajectory.size(), r.stats.frames_localized);
  ASSERT_TRUE(r.aligned);
  EXPECT_GE(r.aligned->matched_fraction, 0.99);
  EXPECT_LT(r.ate_map_frame, 0.05);
  EXPECT_LT(r.aligned->ate_se3.translation_m.rmse, 0.05);
  EXPECT_GT(r.stats.success_rate(), 0.0);
  EXPECT_TRUE(r.map_unchanged);
}

// Camera 0 black for the first 2 s: the unified query (cameras 1 and 2) still relocalizes at
// once, camera-0 retrieval has nothing to query with until the camera comes back.
TEST(Localizer, CameraZeroBlackUnifiedRelocalizesReferenceCameraCannot) {
  int64_t t0 = -1;
  const int64_t black_ns = 2'000'000'000;
  auto blank = [&](MultiFrame* f) {
    if (t0 < 0) t0 = f->t_ns;
    if (f->t_ns - t0 < black_ns) f->images[0] = cv::Mat::zeros(f->images[0].size(), f->images[0].type());
  };
  const LocalizeRun unified = localize(PlaceRetrieval::kUnified, blank, 60);
  ASSERT_TRUE(unified.stats.relocalized);
  EXPECT_LT(unified.stats.first_relocalization_sequence_s, 1.0);
  // The pose came from cameras 1 and 2 alone.
  ASSERT_TRUE(unified.first_relocalized);
  ASSERT_EQ(unified.first_relocalized->inliers_per_camera.size(), 3u);
  EXPECT_EQ(unified.first_relocalized->inliers_per_camera[0], 0);
  EXPECT_EQ(unified.first_relocalized->inliers_per_camera[1] + unified.first_relocalized->inliers_per_camera[2],
            unified.first_relocalized->inliers);
  EXPECT_GE(unified.first_relocalized->inliers, 30);
  EXPECT_EQ(unified.stats.frames_localized + unified.stats.first_relocalization_frame, unified.frames);
  ASSERT_TRUE(unified.aligned);
  EXPECT_LT(unified.ate_map_frame, 0.05);
  t0 = -1;
  const LocalizeRun reference = localize(PlaceRetrieval::kReferenceCamera, blank, 60);
  EXPECT_TRUE(!reference.stats.relocalized || reference.stats.first_relocalization_sequence_s >= 2.0);
  std::printf("camera 0 black for 2 s: unified first at %.2f s, reference camera %s\n",
              unified.stats.first_relocalization_sequence_s,
              reference.stats.relocalized
                  ? (std::to_string(reference.stats.first_relocalization_sequence_s) + " s").c_str()
                  : "never");
}

// Every camera black for 0.5 s in the middle: tracking is lost once, the frames without images
// get no pose, and relocalization brings the pose back at the first frame with images.
TEST(Localizer, TotalBlackoutLosesTrackingThenRelocalizes) {
  int64_t t0 = -1;
  const int64_t from = 3'000'000'000, to = 3'500'000'000;
  std::size_t black_frames = 0;
  auto blank = [&](MultiFrame* f) {
    if (t0 < 0) t0 = f->t_ns;
    if (f->t_ns - t0 < from || f->t_ns - t0 >= to) return;
    ++black_frames;
    for (cv::Mat& im : f->images) im = cv::Mat::zeros(im.size(), im.type());
  };
  const LocalizeRun r = localize(PlaceRetrieval::kUnified, blank, 100);
  ASSERT_TRUE(r.stats.relocalized);
  EXPECT_EQ(r.stats.first_relocalization_frame, 0u);
  EXPECT_EQ(r.stats.tracking_losses, 1u);
  EXPECT_EQ(r.stats.relocalization_successes, 2u);
  EXPECT_EQ(r.stats.relocalization_attempts, 1u + black_frames + 1u);  // the first, each black frame, the return
  EXPECT_EQ(r.stats.frames_localized, r.frames - black_frames);
  for (const StampedPose& p : r.trajectory) {
    EXPECT_FALSE(p.t_ns - t0 >= from && p.t_ns - t0 < to) << "a pose without images at " << p.t_ns;
  }
  ASSERT_TRUE(r.aligned);
  EXPECT_LT(r.ate_map_frame, 0.05);
}

// Independent relocalization attempts at every 10th frame of session 2 (no tracking between):
// the success rate, and every accepted pose within 5 cm / 2 deg of the ground truth (through
// session 1's alignment of the map), with all cameras and with camera 0 black.
struct AttemptSummary {
  int attempts = 0;
  int successes = 0;
  double worst_position_m = 0.0;
  double worst_rotation_deg = 0.0;
  Series ms;
};

AttemptSummary relocalize_every_tenth_frame(PlaceRetrieval retrieval, bool black_camera0) {
  const Session1& s1 = session1();
  const std::unique_ptr<DatasetReader> reader = open_dataset("euroc", session2_sequence(), DatasetReaderOptions());
  const SystemSensors sensors = sensors_from_reader(*reader);
  const SystemConfig config = config_for(sensors.rig);
  std::unique_ptr<Map> map = load_map(s1.map_path, sensors.rig);
  const Vocabulary& vocabulary = test::test_vocabulary();
  RelocalizerOptions options;
  options.retrieval = retrieval;
  options.verifier.min_inliers = config.loop.min_inliers;
  options.verifier.ba.max_solver_time_s = 1e9;  // no wall-clock cap: results independent of the load
  compute_place_descriptors(map.get(), vocabulary, relocalizer_levels_up(options, vocabulary));
  OrbOptions orb;
  orb.max_keypoints = config.features.max_keypoints_per_camera;
  orb.levels = config.features.pyramid_levels;
  orb.scale_factor = static_cast<float>(config.features.scale_factor);
  const OrbFrontend frontend(orb);
  const Relocalizer relocalizer(*map, sensors.rig, frontend, vocabulary, options);
  std::map<int64_t, SE3> truth;
  for (const StampedPose& p : reader->ground_truth()) truth[p.t_ns] = p.T_w_b;
  AttemptSummary out;
  MultiFrame frame;
  while (reader->next(&frame)) {
    if (frame.index % 10 != 0) continue;
    std::vector<FeatureSet> cameras(sensors.rig.size());
    for (std::size_t k = 0; k < sensors.rig.size(); ++k) {
      if (black_camera0 && k == 0) continue;  // a black image has no features
      frontend.extract(frame.images[k], make_valid_mask(sensors.rig.model(k), 8), &cameras[k]);
    }
    const RelocalizationAttempt a = relocalizer.relocalize(&cameras);
    ++out.attempts;
    out.ms.add(a.ms);
    if (!a.success) continue;
    ++out.successes;
    const auto gt = truth.lower_bound(frame.t_ns);
    EXPECT_TRUE(gt != truth.end() && gt->first - frame.t_ns < 5'000'000) << frame.index;
    if (gt == truth.end()) continue;
    const SE3 estimate = s1.T_gt_map * a.T_w_b;
    const double dp = (estimate.translation() - gt->second.translation()).norm();
    const double dr = Eigen::AngleAxisd(estimate.rotation().transpose() * gt->second.rotation()).angle() * 180.0 / test::kPi;
    EXPECT_LT(dp, 0.05) << "frame " << frame.index << ": a wrong relocalization";
    EXPECT_LT(dr, 2.0) << "frame " << frame.index;
    out.worst_position_m = std::max(out.worst_position_m, dp);
    out.worst_rotation_deg = std::max(out.worst_rotation_deg, dr);
  }
  std::printf("relocalization from every 10th frame, %s retrieval%s: %d of %d (%.0f %%), %.1f ms mean, worst %.3f m %.2f deg\n",
              place_retrieval_name(retrieval), black_camera0 ? ", camera 0 black" : "", out.successes, out.attempts,
              100.0 * out.successes / std::max(1, out.attempts), out.ms.summary().mean, out.worst_position_m,
              out.worst_rotation_deg);
  return out;
}

TEST(Localizer, RelocalizesFromMostFramesAndNeverWrongly) {
  const AttemptSummary all = relocalize_every_tenth_frame(PlaceRetrieval::kUnified, false);
  EXPECT_GE(all.successes, all.attempts * 8 / 10);
  const AttemptSummary black = relocalize_every_tenth_frame(PlaceRetrieval::kUnified, true);
  EXPECT_GE(black.successes, black.attempts / 2);
  const AttemptSummary reference = relocalize_every_tenth_frame(PlaceRetrieval::kReferenceCamera, true);
  EXPECT_EQ(reference.successes, 0);  // nothing to query with
  // For comparison (printed): camera 0 alone with every camera working.
  relocalize_every_tenth_frame(PlaceRetrieval::kReferenceCamera, false);
}

TEST(Localizer, RejectsBadOptionsAndEmptyMaps) {
  const test::FisheyeViews views(7);
  Map empty;
  const OrbFrontend orb = test::make_orb();
  EXPECT_THROW(Relocalizer(empty, views.rig(), orb, test::test_vocabulary()), Error);
  EXPECT_THROW(Localizer(empty, views.rig(), orb, test::test_vocabulary()), Error);

  // On the real map: options out of range, a map of another camera count, malformed frames.
  std::unique_ptr<Map> map = load_map(session1().map_path, *map_rig());
  compute_place_descriptors(map.get(), test::test_vocabulary(), 4);
  LocalizerOptions bad;
  bad.relocalize_every = 0;
  EXPECT_THROW(Localizer(*map, *map_rig(), orb, test::test_vocabulary(), bad), Error);
  RelocalizerOptions no_candidates;
  no_candidates.candidates = 0;
  EXPECT_THROW(Relocalizer(*map, *map_rig(), orb, test::test_vocabulary(), no_candidates), Error);
  const Rig two_cameras(std::vector<RigCamera>(map_rig()->cameras().begin(), map_rig()->cameras().begin() + 2));
  EXPECT_THROW(Relocalizer(*map, two_cameras, orb, test::test_vocabulary()), Error);
  Localizer localizer(*map, *map_rig(), orb, test::test_vocabulary());
  MultiFrame frame;
  frame.t_ns = 1000;
  frame.images.assign(2, cv::Mat::zeros(10, 10, CV_8UC1));
  EXPECT_THROW(localizer.process(frame), Error);  // 2 images for 3 cameras
  frame.images.assign(3, cv::Mat::zeros(10, 10, CV_8UC1));
  EXPECT_THROW(localizer.process(frame), Error);  // not the calibrated size
  std::vector<FeatureSet> none(3);
  const LocalizedFrame f = localizer.process_features(frame, none);
  EXPECT_FALSE(f.has_pose);
  EXPECT_TRUE(f.relocalization_attempted);
  EXPECT_THROW(localizer.process_features(frame, none), Error);  // the same timestamp again
  EXPECT_EQ(localizer.stats().relocalization_attempts, 1u);
  EXPECT_EQ(localizer.stats().relocalization_successes, 0u);
  EXPECT_FALSE(localizer.stats().relocalized);
  EXPECT_TRUE(localizer.trajectory().empty());
}

}  // namespace
}  // namespace geoflow
