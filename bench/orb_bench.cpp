// ORB front-end timings: extraction of 500 keypoints at EuRoC (752x480) and VGA (640x480)
// sizes, on a synthetic texture and on the real graf1 image when opencv-doc is installed, and
// brute-force / guided matching of two 500-keypoint sets. Single-threaded.
#include <benchmark/benchmark.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "../tests/features/feature_test_images.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

cv::Mat bench_image(int width, int height, bool real) {
  if (real) {
    cv::Mat graf = cv::imread(test::opencv_doc_data("graf1.png"), cv::IMREAD_GRAYSCALE);
    if (graf.cols >= width && graf.rows >= height) {
      return graf(cv::Rect((graf.cols - width) / 2, (graf.rows - height) / 2, width, height))
          .clone();
    }
    return cv::Mat();
  }
  return test::make_textured_image(width, height, 42);
}

void BM_OrbExtract(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const cv::Mat image = bench_image(width, height, state.range(2) != 0);
  if (image.empty()) {
    state.SkipWithError("graf1.png not installed (opencv-doc)");
    return;
  }
  const OrbFrontend orb;  // 500 keypoints, 8 levels, scale 1.2
  FeatureSet features;
  for (auto _ : state) {
    orb.extract(image, cv::Mat(), &features);
    benchmark::DoNotOptimize(features.descriptors.data);
  }
  state.counters["keypoints"] = static_cast<double>(features.size());
}
BENCHMARK(BM_OrbExtract)
    ->ArgNames({"w", "h", "real"})
    ->Args({752, 480, 0})
    ->Args({640, 480, 0})
    ->Args({752, 480, 1})
    ->Args({640, 480, 1})
    ->Unit(benchmark::kMillisecond);

// OpenCV's own ORB (500 features, same pyramid) on the same images, as a yardstick.
void BM_OpenCvOrbReference(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const cv::Mat image = bench_image(width, height, state.range(2) != 0);
  if (image.empty()) {
    state.SkipWithError("graf1.png not installed (opencv-doc)");
    return;
  }
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(500, 1.2f, 8);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  for (auto _ : state) {
    orb->detectAndCompute(image, cv::noArray(), keypoints, descriptors);
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["keypoints"] = static_cast<double>(keypoints.size());
}
BENCHMARK(BM_OpenCvOrbReference)
    ->ArgNames({"w", "h", "real"})
    ->Args({752, 480, 0})
    ->Args({640, 480, 0})
    ->Args({752, 480, 1})
    ->Args({640, 480, 1})
    ->Unit(benchmark::kMillisecond);

void BM_OrbMatchBruteForce(benchmark::State& state) {
  const cv::Mat image = test::make_textured_image(752, 480, 42);
  cv::Mat rotated;
  cv::warpAffine(image, rotated, cv::getRotationMatrix2D(cv::Point2f(375.5f, 239.5f), 10.0, 1.0),
                 image.size());
  const OrbFrontend orb;
  FeatureSet a, b;
  orb.extract(image, cv::Mat(), &a);
  orb.extract(rotated, cv::Mat(), &b);
  std::size_t n = 0;
  for (auto _ : state) {
    const std::vector<Match> m = orb.match(a, b, MatchOptions());
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}
BENCHMARK(BM_OrbMatchBruteForce)->Unit(benchmark::kMillisecond);

void BM_OrbMatchInWindows(benchmark::State& state) {
  const cv::Mat image = test::make_textured_image(752, 480, 42);
  const OrbFrontend orb;
  FeatureSet a;
  orb.extract(image, cv::Mat(), &a);
  std::vector<WindowQuery> windows(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    windows[i].predicted_uv = a.keypoints[i].uv + Eigen::Vector2f(2.0f, -1.0f);
    windows[i].radius = 15.0f;
  }
  const KeypointGrid grid(a.keypoints, a.image_width, a.image_height);
  for (auto _ : state) {
    const std::vector<Match> m =
        orb.match_in_windows(a.descriptors, windows, a, WindowMatchOptions(), &grid);
    benchmark::DoNotOptimize(m.data());
  }
}
BENCHMARK(BM_OrbMatchInWindows)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace geoflow

// One OpenCV thread: each camera's extraction runs on one thread of its own (cameras are
// extracted in parallel), so the single-thread time is the figure that matters.
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
