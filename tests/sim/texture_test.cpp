#include "sim/texture.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/error.h"
#include "sim/world.h"

namespace geoflow {
namespace {

double patch_ncc(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(fa, ma, sa);
  cv::meanStdDev(fb, mb, sb);
  if (sa[0] < 1e-9 || sb[0] < 1e-9) return 0.0;
  return (fa - ma[0]).dot(fb - mb[0]) / (fa.total() * sa[0] * sb[0]);
}

TEST(ProceduralTexture, DeterministicForASeed) {
  const cv::Mat a = make_procedural_texture_image(300, 200, 300.0, 42, false);
  const cv::Mat b = make_procedural_texture_image(300, 200, 300.0, 42, false);
  ASSERT_EQ(a.type(), CV_8UC1);
  ASSERT_EQ(a.size(), cv::Size(300, 200));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(ProceduralTexture, DifferentSeedsDiffer) {
  const cv::Mat a = make_procedural_texture_image(300, 300, 300.0, 1, false);
  const cv::Mat b = make_procedural_texture_image(300, 300, 300.0, 2, false);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  EXPECT_GT(cv::mean(diff)[0], 20.0);
  EXPECT_LT(std::abs(patch_ncc(a, b)), 0.2);
}

TEST(ProceduralTexture, HasManyCornersAndContrast) {
  // One square metre at 400 texels per metre.
  const cv::Mat tex = make_procedural_texture_image(400, 400, 400.0, 7, false);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(tex, corners, 2000, 0.01, 5.0);
  EXPECT_GT(corners.size(), 300u);
  cv::Scalar mean, stddev;
  cv::meanStdDev(tex, mean, stddev);
  EXPECT_GT(stddev[0], 35.0);
  // Corners everywhere: every 100x100 block (25 cm) has some.
  for (int by = 0; by < 4; ++by) {
    for (int bx = 0; bx < 4; ++bx) {
      int n = 0;
      for (const auto& c : corners) n += (c.x >= bx * 100 && c.x < bx * 100 + 100 && c.y >= by * 100 && c.y < by * 100 + 100);
      EXPECT_GT(n, 5) << "block " << bx << "," << by;
    }
  }
}

TEST(ProceduralTexture, CornersAtCoarseScalesToo) {
  // Seen from far away (the 1/8 mip level), there is still structure to track.
  const cv::Mat tex = make_procedural_texture_image(1600, 1600, 400.0, 9, false);
  const Texture t(tex, 400.0);
  ASSERT_GE(t.levels(), 4);
  const cv::Mat& coarse = t.level(3);
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(coarse, corners, 1000, 0.01, 4.0);
  EXPECT_GT(corners.size(), 100u);
}

TEST(ProceduralTexture, PatchesAreDistinct) {
  const cv::Mat tex = make_procedural_texture_image(600, 600, 400.0, 11, false);
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> pos(0, 600 - 15);
  int similar = 0, trials = 0;
  for (int i = 0; i < 300; ++i) {
    const cv::Rect ra(pos(rng), pos(rng), 15, 15), rb(pos(rng), pos(rng), 15, 15);
    if ((ra & rb).area() > 0) continue;
    ++trials;
    similar += patch_ncc(tex(ra), tex(rb)) > 0.9 ? 1 : 0;
  }
  ASSERT_GT(trials, 200);
  EXPECT_LE(similar, trials / 100);
}

TEST(ProceduralTexture, LowTextureIsNearlyFlat) {
  const cv::Mat low = make_procedural_texture_image(400, 400, 400.0, 5, true);
  const cv::Mat normal = make_procedural_texture_image(400, 400, 400.0, 5, false);
  cv::Scalar m, s;
  cv::meanStdDev(low, m, s);
  EXPECT_LT(s[0], 8.0);
  EXPECT_GT(s[0], 0.5);  // faint, not perfectly flat
  cv::Mat eig_low, eig_normal;
  cv::cornerMinEigenVal(low, eig_low, 5);
  cv::cornerMinEigenVal(normal, eig_normal, 5);
  double max_low = 0.0, max_normal = 0.0;
  cv::minMaxLoc(eig_low, nullptr, &max_low);
  cv::minMaxLoc(eig_normal, nullptr, &max_normal);
  EXPECT_LT(max_low * 50.0, max_normal);
}

TEST(ProceduralTexture, RejectsBadSizes) {
  EXPECT_THROW(make_procedural_texture_image(0, 10, 100.0, 1, false), Error);
  EXPECT_THROW(make_procedural_texture_image(10, 10, 0.0, 1, false), Error);
}

TEST(Texture, MipPyramidHalvesDownToOneTexel) {
  const cv::Mat tex = make_procedural_texture_image(257, 100, 400.0, 3, false);
  const Texture t(tex, 400.0);
  EXPECT_EQ(t.level(0).size(), cv::Size(257, 100));
  EXPECT_EQ(t.level(1).size(), cv::Size(129, 50));
  EXPECT_EQ(t.level(t.levels() - 1).size(), cv::Size(1, 1));
  const double mean0 = cv::mean(t.level(0))[0];
  for (int l = 1; l < t.levels(); ++l) EXPECT_NEAR(cv::mean(t.level(l))[0], mean0, 6.0) << "level " << l;
}

TEST(Texture, SamplesTexelCentresExactlyAndBlendsBetween) {
  cv::Mat img(4, 4, CV_8UC1);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) img.at<uint8_t>(r, c) = static_cast<uint8_t>(10 * c + 50 * r);
  const Texture t(img, 10.0);  // texel = 10 cm
  // Texel (c=2, r=1) centre is at s = 0.25 m, t = 0.15 m.
  EXPECT_NEAR(t.sample({0.25, 0.15}, 0.001), 70.0f, 1e-4);
  // Half way between columns 1 and 2 of row 0.
  EXPECT_NEAR(t.sample({0.20, 0.05}, 0.001), 15.0f, 1e-4);
  // Outside: the edge texel repeats.
  EXPECT_NEAR(t.sample({-1.0, -1.0}, 0.001), 0.0f, 1e-4);
  EXPECT_NEAR(t.sample({5.0, 0.05}, 0.001), 30.0f, 1e-4);
  // A footprint as large as the quad returns the coarsest level (about the mean).
  EXPECT_NEAR(t.sample({0.2, 0.2}, 10.0), static_cast<float>(t.level(t.levels() - 1).at<uint8_t>(0, 0)), 1e-4);
}

TEST(Texture, FootprintSelectsBlurrierLevels) {
  const cv::Mat tex = make_procedural_texture_image(512, 512, 400.0, 21, false);
  const Texture t(tex, 400.0);
  // Variance of samples on a grid decreases as the footprint grows (anti-aliasing).
  auto spread = [&](double footprint) {
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int i = 0; i < 40; ++i)
      for (int j = 0; j < 40; ++j) {
        const double v = t.sample({0.1 + i * 0.02, 0.1 + j * 0.02}, footprint);
        sum += v;
        sum2 += v * v;
        ++n;
      }
    return sum2 / n - (sum / n) * (sum / n);
  };
  const double fine = spread(0.001), mid = spread(0.02), coarse = spread(0.2);
  EXPECT_GT(fine, mid);
  EXPECT_GT(mid, coarse);
  // Anisotropic filtering with a round footprint equals isotropic sampling.
  EXPECT_NEAR(t.sample_anisotropic({0.3, 0.4}, {1.0, 0.0}, 0.01, 0.01), t.sample({0.3, 0.4}, 0.01), 1e-4);
  // A long footprint along s averages more than the isotropic one of its minor axis.
  const float aniso = t.sample_anisotropic({0.3, 0.4}, {1.0, 0.0}, 0.005, 0.04);
  EXPECT_GE(aniso, 0.0f);
  EXPECT_LE(aniso, 255.0f);
}

World two_quad_world() {
  World w;
  w.quads.push_back(make_quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2.0, 1.0, 100));
  w.quads.push_back(make_quad({0, 0, 1}, {1, 0, 0}, {0, 0, -1}, 1.0, 0.5, 200));
  w.quads.back().low_texture = true;
  return w;
}

TEST(SceneTextures, OneTexturePerQuadAtTheAskedDensity) {
  const World w = two_quad_world();
  TextureOptions opt;
  opt.texels_per_metre = 100.0;
  const SceneTextures textures(w, opt);
  ASSERT_EQ(textures.size(), 2u);
  EXPECT_EQ(textures.texture(0).level(0).size(), cv::Size(200, 100));
  EXPECT_EQ(textures.texture(1).level(0).size(), cv::Size(100, 50));
  EXPECT_DOUBLE_EQ(textures.texels_per_metre(), 100.0);
  // Same seeds, same textures; the low-texture flag is honoured.
  const cv::Mat expected = make_procedural_texture_image(100, 50, 100.0, 200, true);
  EXPECT_EQ(cv::norm(textures.texture(1).level(0), expected, cv::NORM_INF), 0.0);
}

TEST(SceneTextures, DensityIsCappedByTheTexelBudget) {
  const World w = two_quad_world();  // 2.5 m^2
  TextureOptions opt;
  opt.texels_per_metre = 1000.0;    // 2.5 M texels wanted
  opt.max_total_texels = 250000;    // 10x fewer
  const SceneTextures textures(w, opt);
  EXPECT_NEAR(textures.texels_per_metre(), 1000.0 / std::sqrt(10.0), 1e-6);
  std::size_t level0 = textures.texture(0).level(0).total() + textures.texture(1).level(0).total();
  EXPECT_LT(level0, 260000u);
}

TEST(SceneTextures, ImagesFromAFolder) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "geoflow_texture_folder_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  EXPECT_THROW(load_texture_images(dir.string()), InputError);  // empty folder
  cv::Mat img(64, 128, CV_8UC1);
  cv::randu(img, 0, 255);
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), img));
  const World w = two_quad_world();
  TextureOptions opt;
  opt.texels_per_metre = 64.0;
  opt.image_folder = dir.string();
  opt.image_tile_metres = 2.0;  // 128 texels: the image at its own size, tiled
  const SceneTextures textures(w, opt);
  const cv::Mat& t0 = textures.texture(0).level(0);
  ASSERT_EQ(t0.size(), cv::Size(128, 64));
  // The texture is the image shifted cyclically: every texel value occurs in the image row.
  cv::Mat row_sorted_tex, row_sorted_img;
  cv::sort(t0.row(10), row_sorted_tex, cv::SORT_EVERY_ROW);
  bool found_row = false;
  for (int r = 0; r < img.rows && !found_row; ++r) {
    cv::sort(img.row(r), row_sorted_img, cv::SORT_EVERY_ROW);
    found_row = cv::norm(row_sorted_tex, row_sorted_img, cv::NORM_INF) == 0.0;
  }
  EXPECT_TRUE(found_row);
  EXPECT_THROW(load_texture_images((dir / "missing").string()), InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace geoflow
