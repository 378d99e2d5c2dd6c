// ORB front-end timings: extraction of 500 keypoints at EuRoC (752x480) and VGA (640x480)
// sizes on a synthetic texture, on OpenCV's graf1 (opencv-doc) and on real recordings' frames
// (EuRoC V1_01 cam0, TUM fr1/rpy, from ../shared/data when present), against cv::ORB; and
// brute-force / guided matching of two 500-keypoint sets. Single-threaded.
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../tests/features/feature_test_images.h"
#include "features/orb/orb_frontend.h"

namespace geoflow {
namespace {

enum class BenchImage { kSynthetic = 0, kGraf1 = 1, kEuroc = 2, kTum = 3 };

// The first image (by name) of a folder, or "" when it is missing.
std::string first_png(const std::filesystem::path& folder) {
  std::error_code ec;
  std::string first;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.path().extension() == ".png" && (first.empty() || entry.path().string() < first)) {
      first = entry.path().string();
    }
  }
  return first;
}

std::string bench_image_path(BenchImage which) {
  const std::filesystem::path data = std::filesystem::path(GEOFLOW_SOURCE_DIR) / ".." / "shared" / "data";
  switch (which) {
    case BenchImage::kGraf1: return test::opencv_doc_data("graf1.png");
    case BenchImage::kEuroc: return first_png(data / "euroc_v101_micro" / "mav0" / "cam0" / "data");
    case BenchImage::kTum:
      return first_png(data / "tum_rgbd_freiburg1_rpy_first10s" / "rgbd_dataset_freiburg1_rpy" / "rgb");
    case BenchImage::kSynthetic: break;
  }
  return "";
}

// The image cropped (centred) to width x height; empty when it is not there or too small.
cv::Mat bench_image(int width, int height, BenchImage which) {
  if (which == BenchImage::kSynthetic) return test::make_textured_image(width, height, 42);
  const std::string path = bench_image_path(which);
  const cv::Mat image = path.empty() ? cv::Mat() : cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.cols < width || image.rows < height) return cv::Mat();
  return image(cv::Rect((image.cols - width) / 2, (image.rows - height) / 2, width, height)).clone();
}

// With --benchmark_repetitions: the least time of the repetitions, the figure least disturbed by
// other load on a shared machine.
double min_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

// Arguments: width, height, image (BenchImage), and for ours the low FAST threshold of the
// retry in cells without corners (ORB-SLAM's 7; 20 = no retry, cv::ORB's single threshold).
void BM_OrbExtract(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const cv::Mat image = bench_image(width, height, static_cast<BenchImage>(state.range(2)));
  if (image.empty()) {
    state.SkipWithError("image not installed (opencv-doc, ../shared/data)");
    return;
  }
  OrbOptions options;  // 500 keypoints, 8 levels, scale 1.2, FAST 20
  options.min_fast_threshold = static_cast<int>(state.range(3));
  const OrbFrontend orb(options);
  FeatureSet features;
  for (auto _ : state) {
    orb.extract(image, cv::Mat(), &features);
    benchmark::DoNotOptimize(features.descriptors.data);
  }
  state.counters["keypoints"] = static_cast<double>(features.size());
}
BENCHMARK(BM_OrbExtract)
    ->ArgNames({"w", "h", "image", "min_fast"})
    ->ArgsProduct({{752}, {480}, {0, 1, 2}, {7, 20}})
    ->ArgsProduct({{640}, {480}, {0, 1, 3}, {7, 20}})
    ->ComputeStatistics("min", min_of)
    ->Unit(benchmark::kMillisecond);

// OpenCV's own ORB (500 features, same pyramid) on the same images, as a yardstick.
void BM_OpenCvOrbReference(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const cv::Mat image = bench_image(width, height, static_cast<BenchImage>(state.range(2)));
  if (image.empty()) {
    state.SkipWithError("image not installed (opencv-doc, ../shared/data)");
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
    ->ArgNames({"w", "h", "image"})
    ->ArgsProduct({{752}, {480}, {0, 1, 2}})
    ->ArgsProduct({{640}, {480}, {0, 1, 3}})
    ->ComputeStatistics("min", min_of)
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
// The heap kept as the pipeline keeps it: there, images and maps keep glibc's heap large, while a
// benchmark loop alone lets glibc give the pyramid's memory back after every call and fault it
// in again on the next (a third of the time measured otherwise; docs/results.md).
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_MMAP_THRESHOLD, 1 << 28);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
