// The place test: a small vocabulary trained on simulator images of one room recognises, in
// another room (and a corridor), the same place seen from another viewpoint (25 cm and 10 deg
// away) as the best of a database of >= 10 other places.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "features/orb/bow_database.h"
#include "features/orb/orb_extractor.h"
#include "features/orb/vocabulary.h"
#include "features/orb/vocabulary_training.h"
#include "sim/render.h"
#include "sim/rig_presets.h"
#include "sim/sequence_presets.h"
#include "sim/texture.h"
#include "sim/world.h"

namespace geoflow {
namespace {

constexpr double kPi = 3.14159265358979323846;
// 451 x 288 images (the EuRoC-like camera at 0.6 scale) on 120 texels/m textures keep the
// rendering of the ~100 images to a few seconds of CPU. A k = 8, L = 4 vocabulary (4096 words)
// separated true places from distractors by only ~5% in L1 score here; k = 10, L = 5 by 15-40%.
constexpr double kImageScale = 0.6;
constexpr double kTexelsPerMetre = 120.0;

// Body pose at (x, y, z) looking along yaw (about world z) and pitched by `pitch` (positive
// tilts the view down: body y is the pitch axis).
SE3 body_pose(double x, double y, double z, double yaw, double pitch = 0.0) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  return SE3(R, Eigen::Vector3d(x, y, z));
}

// Renders world views through the mono EuRoC-like camera and extracts ORB features.
class SimulatedViews {
 public:
  SimulatedViews(World world, double texels_per_metre)
      : world_(std::move(world)),
        textures_(world_, texture_options(texels_per_metre)),
        renderer_(world_, textures_, scale_rig(make_mono_pinhole_rig(), kImageScale),
                  render_options()),
        extractor_(orb_options()) {}

  cv::Mat descriptors(const SE3& T_w_b, uint64_t noise_seed) const {
    const RenderedView view = renderer_.render(0, T_w_b, CameraLighting(), noise_seed);
    std::vector<Keypoint> keypoints;
    cv::Mat descriptors;
    extractor_.extract(view.image, cv::Mat(), &keypoints, &descriptors);
    return descriptors;
  }

 private:
  static TextureOptions texture_options(double texels_per_metre) {
    TextureOptions o;
    o.texels_per_metre = texels_per_metre;
    return o;
  }
  static RenderOptions render_options() {
    RenderOptions o;
    o.threads = 2;
    return o;
  }
  static OrbOptions orb_options() {
    OrbOptions o;
    o.max_keypoints = 1000;
    return o;
  }
  World world_;
  SceneTextures textures_;
  RigRenderer renderer_;
  OrbExtractor extractor_;
};

std::vector<BinaryDescriptor> as_binary(const cv::Mat& m) { return binary_descriptors_from_mat(m); }

// Trains a k = 10, L = 5 vocabulary on 48 views of a room the place tests never look at.
const Vocabulary& room_vocabulary() {
  static const Vocabulary* vocabulary = [] {
    const SimulatedViews training(make_room_world(101), kTexelsPerMetre);
    std::vector<std::vector<BinaryDescriptor>> images;
    constexpr int kTrainingImages = 48;
    for (int i = 0; i < kTrainingImages; ++i) {
      const double a = 2.0 * kPi * i / kTrainingImages;
      const SE3 pose = body_pose(2.0 * std::cos(a), 1.3 * std::sin(a), 1.4 + 0.1 * (i % 3),
                                 a + (i % 2 ? 0.6 : -0.4), 0.15 * ((i % 3) - 1));
      images.push_back(as_binary(training.descriptors(pose, 1000 + i)));
    }
    VocabularyTrainingOptions options;
    options.branching = 10;
    options.levels = 5;
    options.seed = 5;
    options.threads = 2;
    return new Vocabulary(train_vocabulary(images, options).vocabulary);
  }();
  return *vocabulary;
}

struct Place {
  SE3 pose;   // database view
  SE3 query;  // the same place from another viewpoint
};

// For every place, the query's best database entry must be that place. Prints the ranking
// margins for the report.
void expect_places_recognised(const SimulatedViews& views, const std::vector<Place>& places,
                              const char* name) {
  const Vocabulary& vocabulary = room_vocabulary();
  BowDatabase database(vocabulary.scoring());
  for (std::size_t i = 0; i < places.size(); ++i) {
    BowVector v;
    vocabulary.transform(views.descriptors(places[i].pose, 2000 + i), &v);
    ASSERT_FALSE(v.empty());
    ASSERT_EQ(database.add(v), i);
  }
  double worst_ratio = 1e9, mean_true = 0.0, mean_other = 0.0;
  for (std::size_t i = 0; i < places.size(); ++i) {
    BowVector q;
    vocabulary.transform(views.descriptors(places[i].query, 3000 + i), &q);
    const std::vector<BowDatabase::Result> results = database.query(q, places.size());
    ASSERT_GE(results.size(), 2u);
    EXPECT_EQ(results[0].id, i) << name << " place " << i << ": best is " << results[0].id << " ("
                                << results[0].score << "), second " << results[1].id << " ("
                                << results[1].score << ")";
    double true_score = 0.0, best_other = 0.0;
    for (const auto& r : results) {
      if (r.id == i)
        true_score = r.score;
      else
        best_other = std::max(best_other, r.score);
    }
    worst_ratio = std::min(worst_ratio, true_score / std::max(best_other, 1e-9));
    mean_true += true_score / static_cast<double>(places.size());
    mean_other += best_other / static_cast<double>(places.size());
  }
  std::printf(
      "%s: %zu places; true place L1 score %.3f on average, best distractor %.3f; worst ratio "
      "%.2f\n",
      name, places.size(), mean_true, mean_other, worst_ratio);
}

// Shifts a pose `lateral` metres to its left and turns it by `yaw`.
SE3 moved(double x, double y, double z, double yaw, double lateral, double dyaw,
          double pitch = 0.0) {
  return body_pose(x - lateral * std::sin(yaw), y + lateral * std::cos(yaw), z, yaw + dyaw, pitch);
}

// The query of a place: 25 cm to the side (alternating left/right) and turned 10 deg
// (alternating), 5 cm higher.
SE3 query_of(double x, double y, double z, double yaw, double pitch, int i) {
  const double side = i % 2 ? 0.25 : -0.25;
  const double turn = (i % 4 < 2 ? 10.0 : -10.0) * kPi / 180.0;
  return moved(x, y, z + 0.05, yaw, side, turn, pitch);
}

TEST(VocabularyPlace, SamePlaceFromAnotherViewpointRanksFirstInARoom) {
  const SimulatedViews views(make_room_world(7), kTexelsPerMetre);
  // 12 places, 11 of them distractors for each query: ten views of wall stretches 1.4 m in
  // front of the camera (2 on each short wall, 3 on each long wall: the stretches do not
  // overlap) and two of the floor.
  std::vector<Place> places;
  auto add = [&](double x, double y, double yaw, double pitch) {
    const int i = static_cast<int>(places.size());
    places.push_back({body_pose(x, y, 1.5, yaw, pitch), query_of(x, y, 1.5, yaw, pitch, i)});
  };
  const double wx = kRoomHalfX - 1.4, wy = kRoomHalfY - 1.4, down = 0.15;
  for (double y : {-1.5, 1.5}) add(wx, y, 0.0, down);
  for (double x : {2.7, 0.0, -2.7}) add(x, wy, 0.5 * kPi, down);
  for (double y : {1.5, -1.5}) add(-wx, y, kPi, down);
  for (double x : {-2.7, 0.0, 2.7}) add(x, -wy, -0.5 * kPi, down);
  add(-1.5, 0.0, 0.0, 1.35);  // floor
  add(1.5, 0.0, kPi, 1.35);
  expect_places_recognised(views, places, "room");
}

TEST(VocabularyPlace, SamePlaceFromAnotherViewpointRanksFirstInACorridor) {
  const SimulatedViews views(make_corridor_loop_world(7), kTexelsPerMetre);
  // 12 places on the corridor centreline (|x| = 13.75 or |y| = 4.75), 4-5 m apart, each
  // looking at a side wall 1.25 m away (alternately the outer and the inner one).
  std::vector<Place> places;
  const double cx = kCorridorOuterHalfX - 0.5 * kCorridorWidth,
               cy = kCorridorOuterHalfY - 0.5 * kCorridorWidth;
  auto add = [&](double x, double y, double yaw) {
    const int i = static_cast<int>(places.size());
    places.push_back({body_pose(x, y, 1.5, yaw, 0.1), query_of(x, y, 1.5, yaw, 0.1, i)});
  };
  for (int i = 0; i < 5; ++i)
    add(-10.0 + 5.0 * i, -cy, i % 2 ? 0.5 * kPi : -0.5 * kPi);             // south side
  for (int i = 0; i < 2; ++i) add(cx, -2.0 + 4.0 * i, i % 2 ? kPi : 0.0);  // east side
  for (int i = 0; i < 5; ++i)
    add(10.0 - 5.0 * i, cy, i % 2 ? -0.5 * kPi : 0.5 * kPi);  // north side
  expect_places_recognised(views, places, "corridor");
}

}  // namespace
}  // namespace geoflow
