#include "mapping/rotated_view.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "camera/camera_factory.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

// Two 320x240 pinholes of 110 deg horizontal field of view turned 90 deg from each other (the
// second looks along the first one's -x, i.e. to its left), 7 cm apart along each one's axis
// like the front and left cameras of room-rig3-pinhole, both looking at a textured plane
// across their overlap, 2 m from the first camera along the bisector of their axes.
struct EdgePair {
  std::shared_ptr<CameraModel> model = make_camera_model("pinhole-radtan", 320, 240, {112.0, 112.0, 159.5, 119.5}, {});
  Eigen::Matrix3d R_ci_cj;
  Eigen::Vector3d c_j{-0.07, 0.0, -0.07};  // camera j's centre in camera i
  Eigen::Vector3d normal = Eigen::Vector3d(-1.0, 0.0, 1.0).normalized();
  double plane_distance = 2.0;
  double texel_m;  // texture resolution on the plane (a pixel is about 2.5 cm at 3 m)
  cv::Mat texture;  // CV_32F, smooth random pattern (blurred over 2 texels)
  cv::Mat image_i, image_j;

  explicit EdgePair(double texel_metres) : texel_m(texel_metres) {
    R_ci_cj << 0, 0, -1, 0, 1, 0, 1, 0, 0;
    cv::Mat noise(600, 600, CV_32F);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
    cv::GaussianBlur(noise, texture, cv::Size(0, 0), 2.0);
    cv::normalize(texture, texture, 0.0, 255.0, cv::NORM_MINMAX);
    image_i = render(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
    image_j = render(R_ci_cj, c_j);
  }

  // Range along camera i's unit bearing f to the plane.
  double range_to_plane(const Eigen::Vector3d& f) const { return plane_distance / normal.dot(f); }

  cv::Mat render(const Eigen::Matrix3d& R_ci_c, const Eigen::Vector3d& origin) const {
    const Eigen::Vector3d e1 = Eigen::Vector3d(1.0, 0.0, 1.0).normalized(), e2 = Eigen::Vector3d::UnitY();
    cv::Mat image(model->height(), model->width(), CV_8U, cv::Scalar(0));
    for (int v = 0; v < image.rows; ++v) {
      for (int u = 0; u < image.cols; ++u) {
        Eigen::Vector3d b;
        if (!model->unproject(Eigen::Vector2d(u, v), &b)) continue;
        const Eigen::Vector3d dir = R_ci_c * b.normalized();
        if (normal.dot(dir) <= 1e-6) continue;
        const Eigen::Vector3d X = origin + (plane_distance - normal.dot(origin)) / normal.dot(dir) * dir;
        const float s = static_cast<float>(300.0 + e1.dot(X) / texel_m), t = static_cast<float>(300.0 + e2.dot(X) / texel_m);
        if (s < 0 || t < 0 || s >= texture.cols - 1 || t >= texture.rows - 1) continue;
        cv::Mat px;
        cv::getRectSubPix(texture, cv::Size(1, 1), cv::Point2f(s, t), px, CV_32F);
        image.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(px.at<float>(0, 0));
      }
    }
    return image;
  }
};

// A grid over camera i's overlap strip (its left edge), which sees the plane.
std::vector<Eigen::Vector2d> strip_pixels() {
  std::vector<Eigen::Vector2d> pixels;
  for (int v = 30; v <= 210; v += 15) {
    for (int u = 10; u <= 40; u += 10) pixels.emplace_back(u, v);
  }
  return pixels;
}

// Fine texture (5 mm texels): every 11 x 11 patch is distinctive.
TEST(RotatedViewTest, EpipolarSearchFindsTheRangeOfEdgeOverlapPixels) {
  const EdgePair s(0.005);
  const RotatedView view(*s.model, *s.model, s.R_ci_cj);
  const cv::Mat warped = view.warp(s.image_j);
  EpipolarSearchOptions o;
  int found = 0, tried = 0;
  std::vector<double> errors;
  for (const Eigen::Vector2d& uv : strip_pixels()) {
    Eigen::Vector3d f;
    ASSERT_TRUE(s.model->unproject(uv, &f));
    f.normalize();
    ++tried;
    const std::optional<double> r = view.search_range(s.image_i, warped, uv, 1.0f, f, s.c_j, o);
    if (!r) continue;
    ++found;
    errors.push_back(std::abs(*r / s.range_to_plane(f) - 1.0));
  }
  ASSERT_GT(tried, 40);
  std::sort(errors.begin(), errors.end());
  std::printf("found %d of %d, median range error %.2f %%, worst %.2f %%\n", found, tried,
              errors.empty() ? -1.0 : 100 * errors[errors.size() / 2], errors.empty() ? -1.0 : 100 * errors.back());
  // Measured: 52 of 52 found, median range error 0.45 %, worst 2.1 % (ranges 2-3 m; the 10 cm
  // baseline moves a point ~13 px per 1/m of inverse range at this resolution).
  EXPECT_GE(found, tried * 9 / 10);
  ASSERT_FALSE(errors.empty());
  EXPECT_LT(errors[errors.size() / 2], 0.01);
  EXPECT_LT(errors.back(), 0.03);
}

// Without texture there is nothing to match: the search declines rather than guessing.
TEST(RotatedViewTest, FlatPatchesAreNotSearched) {
  const EdgePair s(0.005);
  const RotatedView view(*s.model, *s.model, s.R_ci_cj);
  const cv::Mat flat(s.image_i.size(), CV_8U, cv::Scalar(128));
  Eigen::Vector3d f;
  ASSERT_TRUE(s.model->unproject(Eigen::Vector2d(20, 120), &f));
  EXPECT_FALSE(view.search_range(flat, view.warp(flat), Eigen::Vector2d(20, 120), 1.0f, f.normalized(), s.c_j,
                                 EpipolarSearchOptions())
                   .has_value());
}

// Descriptors of camera j's keypoints described on the rotated view match camera i's own
// descriptors of the same plane points much better than j's raw ones (the shear at the edges).
// Texture at about the pixel scale (2 cm texels): finer detail aliases differently in the two
// renderings, which no descriptor can undo.
TEST(RotatedViewTest, RotatedDescriptorsMatchAcrossNinetyDegrees) {
  const EdgePair s(0.02);
  const RotatedView view(*s.model, *s.model, s.R_ci_cj);
  const OrbFrontend orb;
  std::vector<Keypoint> kp_i, kp_j;
  std::vector<Eigen::Vector3d> bearings_j;
  for (const Eigen::Vector2d& uv : strip_pixels()) {
    Eigen::Vector3d f;
    ASSERT_TRUE(s.model->unproject(uv, &f));
    f.normalize();
    const Eigen::Vector3d X = s.range_to_plane(f) * f;
    Eigen::Vector2d uv_j;
    if (!s.model->project(s.R_ci_cj.transpose() * (X - s.c_j), &uv_j) || !s.model->in_image(uv_j, 20)) continue;
    if (uv.y() < 40 || uv.y() > 200) continue;  // keep away from the top and bottom edges
    Keypoint a, b;
    a.uv = uv.cast<float>();
    b.uv = uv_j.cast<float>();
    kp_i.push_back(a);
    kp_j.push_back(b);
    Eigen::Vector3d fj;
    ASSERT_TRUE(s.model->unproject(uv_j, &fj));
    bearings_j.push_back(fj);
  }
  ASSERT_GE(kp_i.size(), 10u);
  cv::Mat d_i, d_j_raw;
  std::vector<Keypoint> raw_j = kp_j;
  orb.describe(s.image_i, &kp_i, &d_i);
  orb.describe(s.image_j, &raw_j, &d_j_raw);
  std::vector<bool> valid;
  const cv::Mat d_j_rotated = view.describe(orb, s.image_j, kp_j, bearings_j, &valid);
  double raw = 0.0, rotated = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < kp_i.size(); ++k) {
    if (!valid[k]) continue;
    raw += orb.descriptor_distance(d_i.row(static_cast<int>(k)), d_j_raw.row(static_cast<int>(k)));
    rotated += orb.descriptor_distance(d_i.row(static_cast<int>(k)), d_j_rotated.row(static_cast<int>(k)));
    ++n;
  }
  ASSERT_GE(n, 10);
  raw /= n;
  rotated /= n;
  std::printf("mean ORB distance of %d true pairs: raw %.1f, rotated view %.1f bits\n", n, raw, rotated);
  // Measured: 44 pairs, mean distance raw 75.2 bits, rotated view 32.5 bits; the front-end's
  // strict match threshold is 50.
  EXPECT_LT(rotated, 50.0);
  EXPECT_LT(rotated, 0.6 * raw);
}

}  // namespace
}  // namespace geoflow
