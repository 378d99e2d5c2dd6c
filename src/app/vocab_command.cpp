// `geoflow vocab`: train a bag-of-words vocabulary from image folders or EuRoC datasets, print
// a vocabulary's header and statistics, and convert between the text (ORBvoc.txt) and binary
// formats.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.h"
#include "app/default_vocabulary.h"
#include "app/output_paths.h"
#include "app/training_images.h"
#include "common/error.h"
#include "features/orb/orb_extractor.h"
#include "features/orb/vocabulary.h"
#include "features/orb/vocabulary_io.h"
#include "features/orb/vocabulary_training.h"

namespace geoflow::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm" ||
         ext == ".bmp" || ext == ".tif" || ext == ".tiff";
}

std::vector<std::string> images_in(const fs::path& folder) {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && is_image_file(entry.path()))
      files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The image folders of one --images argument: DIR/mav0/cam*/data (EuRoC), DIR/cam*/data (the
// mav0 folder itself), or DIR.
std::vector<fs::path> image_folders(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(dir, "not a folder");
  for (const fs::path& base : {root / "mav0", root}) {
    if (!fs::is_directory(base, ec)) continue;
    std::vector<fs::path> cams;
    for (const auto& entry : fs::directory_iterator(base)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && name.rfind("cam", 0) == 0 &&
          fs::is_directory(entry.path() / "data", ec)) {
        cams.push_back(entry.path() / "data");
      }
    }
    if (!cams.empty()) {
      std::sort(cams.begin(), cams.end());
      return cams;
    }
  }
  return {root};
}

struct TrainArguments {
  std::vector<std::string> images;
  std::vector<std::string> image_lists;
  std::string out;
  int k = 10;
  int levels = 6;
  int max_features = 1000;
  uint64_t seed = 1;
  std::string format = "binary";
  int every = 1;
  int max_images = 0;
  int threads = 0;
  int max_iterations = 30;
  int max_size = 0;  // long side in pixels after downscaling (0: as read)
};

void run_train(const TrainArguments& args) {
  if (args.images.empty() && args.image_lists.empty())
    throw Error("vocab train: give --images FOLDER... or --image-list FILE...");
  if (args.out.empty()) throw Error("vocab train: --out is required");
  if (args.k < 2 || args.k > 1000) throw Error("vocab train: --k must be in [2, 1000]");
  if (args.levels < 1 || args.levels > 32) throw Error("vocab train: --levels must be in [1, 32]");
  if (args.max_features < 1) throw Error("vocab train: --max-features must be >= 1");
  if (args.every < 1) throw Error("vocab train: --every must be >= 1");
  if (args.max_images < 0) throw Error("vocab train: --max-images must be >= 0");
  if (args.threads < 0) throw Error("vocab train: --threads must be >= 0");
  if (args.max_size < 0) throw Error("vocab train: --max-size must be >= 0");
  const VocabularyFormat format = parse_vocabulary_format(args.format);
  std::vector<NamedPath> image_folders_in;
  for (const std::string& dir : args.images) image_folders_in.push_back({"--images", dir});
  std::vector<NamedPath> lists_in;
  for (const std::string& list : args.image_lists) lists_in.push_back({"--image-list", list});
  check_output_paths({{"--out", args.out}}, lists_in, image_folders_in);
  const int threads = args.threads == 0
                          ? std::max(1, static_cast<int>(std::thread::hardware_concurrency()))
                          : args.threads;
  const Clock::time_point start = Clock::now();

  std::vector<std::string> files;
  std::size_t folders = 0;
  for (const std::string& dir : args.images) {
    for (const fs::path& folder : image_folders(dir)) {
      const std::vector<std::string> all = images_in(folder);
      if (all.empty())
        throw InputError(folder.string(), "no images (png, jpg, pgm, bmp, tif) in this folder");
      ++folders;
      for (std::size_t i = 0; i < all.size(); i += static_cast<std::size_t>(args.every))
        files.push_back(all[i]);
    }
  }
  for (const std::string& list : args.image_lists) {
    const std::vector<std::string> listed = read_image_list(list);
    ++folders;
    for (std::size_t i = 0; i < listed.size(); i += static_cast<std::size_t>(args.every))
      files.push_back(listed[i]);
  }
  if (args.max_images > 0 && files.size() > static_cast<std::size_t>(args.max_images)) {
    // Keep an even spread over all folders rather than the first ones.
    std::vector<std::string> kept;
    const double step = static_cast<double>(files.size()) / args.max_images;
    for (int i = 0; i < args.max_images; ++i)
      kept.push_back(files[static_cast<std::size_t>(i * step)]);
    files = std::move(kept);
  }
  if (files.size() < 2)
    throw Error("vocab train: need at least 2 training images (IDF weights count images)");
  std::printf(
      "vocab train: %zu images from %zu folder(s) or list(s), up to %d ORB features each%s, %d threads\n",
      files.size(), folders, args.max_features,
      args.max_size > 0 ? (", long side at most " + std::to_string(args.max_size) + " px").c_str() : "", threads);
  std::fflush(stdout);

  OrbOptions orb;
  orb.max_keypoints = args.max_features;
  const OrbExtractor extractor(orb);
  std::vector<std::vector<BinaryDescriptor>> descriptors(files.size());
  std::vector<std::string> errors(files.size());
  std::vector<double> megapixels(files.size(), 0.0);
  std::atomic<std::size_t> next{0}, done{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < files.size(); i = next++) {
      const cv::Mat read = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
      if (read.empty()) {
        errors[i] = "cannot read the image";
        continue;
      }
      // Wallpapers of up to 16 Mpx against SLAM frames of ~0.3 Mpx: at full size their ORB
      // features would describe texture finer than a camera at walking range ever sees.
      const cv::Mat gray = downscale_to_max_side(read, args.max_size);
      megapixels[i] = 1e-6 * static_cast<double>(gray.total());
      std::vector<Keypoint> keypoints;
      cv::Mat rows;
      extractor.extract(gray, cv::Mat(), &keypoints, &rows);
      descriptors[i] = binary_descriptors_from_mat(rows);
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!errors[i].empty()) throw InputError(files[i], errors[i]);
  }
  std::size_t total = 0;
  for (const auto& d : descriptors) total += d.size();
  double total_mpx = 0.0;
  for (double m : megapixels) total_mpx += m;
  std::printf("vocab train: %zu descriptors (%.1f per image) from %.1f Mpx extracted in %.1f s\n", total,
              static_cast<double>(total) / static_cast<double>(files.size()), total_mpx, seconds_since(start));
  std::fflush(stdout);

  VocabularyTrainingOptions options;
  options.branching = args.k;
  options.levels = args.levels;
  options.seed = args.seed;
  options.threads = threads;
  options.max_iterations = args.max_iterations;
  const Clock::time_point train_start = Clock::now();
  options.progress = [&](int level, std::size_t nodes) {
    std::printf("vocab train: level %d/%d done, %zu nodes, %.1f s\n", level, args.levels, nodes,
                seconds_since(train_start));
    std::fflush(stdout);
  };
  const VocabularyTrainingResult trained = train_vocabulary(descriptors, options);
  const Vocabulary& voc = trained.vocabulary;
  std::size_t stop_words = 0;
  for (uint32_t w = 0; w < voc.num_words(); ++w) stop_words += voc.word_weight(w) == 0.0 ? 1 : 0;
  std::printf(
      "vocab train: k=%d L=%d: %zu words, %zu nodes, mean word depth %.2f, %zu stop words (in "
      "every image), "
      "%zu of %zu splits stopped at %d iterations; trained in %.1f s\n",
      voc.branching(), voc.levels(), voc.num_words(), voc.num_nodes(), voc.mean_word_depth(),
      stop_words, trained.unconverged_splits, trained.splits, args.max_iterations,
      seconds_since(train_start));
  if (2 * stop_words > voc.num_words()) {
    std::printf(
        "vocab train: warning: most words occur in every training image (idf 0, ignored when "
        "scoring); "
        "use more (and more varied) images or a larger k / L\n");
  }
  save_vocabulary(args.out, voc, format);
  std::printf("vocab train: wrote %s (%s, %ju bytes), total %.1f s\n", args.out.c_str(),
              vocabulary_format_name(format), static_cast<uintmax_t>(fs::file_size(args.out)),
              seconds_since(start));
}

void run_info(const std::string& path) {
  const Clock::time_point start = Clock::now();
  const VocabularyFormat format = detect_vocabulary_format(path);
  const Vocabulary voc = load_vocabulary(path);
  const double load_ms = 1e3 * seconds_since(start);
  std::vector<std::size_t> per_level(static_cast<std::size_t>(voc.levels()) + 1, 0);
  double min_w = 0.0, max_w = 0.0, sum_w = 0.0;
  std::size_t stop_words = 0;
  for (uint32_t w = 0; w < voc.num_words(); ++w) {
    const double weight = voc.word_weight(w);
    ++per_level[static_cast<std::size_t>(voc.node_level(voc.word_node(w)))];
    min_w = w == 0 ? weight : std::min(min_w, weight);
    max_w = w == 0 ? weight : std::max(max_w, weight);
    sum_w += weight;
    stop_words += weight == 0.0 ? 1 : 0;
  }
  std::printf("file:       %s (%s, %ju bytes)\n", path.c_str(), vocabulary_format_name(format),
              static_cast<uintmax_t>(fs::file_size(path)));
  std::printf("k, L:       %d, %d\n", voc.branching(), voc.levels());
  std::printf("weighting:  %s\n", bow_weighting_name(voc.weighting()));
  std::printf("scoring:    %s\n", bow_scoring_name(voc.scoring()));
  std::printf("nodes:      %zu (with the root)\n", voc.num_nodes());
  std::printf("words:      %zu, mean depth %.2f\n", voc.num_words(), voc.mean_word_depth());
  std::printf("words per level:");
  for (std::size_t l = 1; l < per_level.size(); ++l) std::printf(" %zu", per_level[l]);
  std::printf("\n");
  std::printf("weights:    min %.4g, max %.4g, mean %.4g, %zu stop words (weight 0)\n", min_w,
              max_w, sum_w / static_cast<double>(std::max<std::size_t>(voc.num_words(), 1)),
              stop_words);
  std::printf("load time:  %.1f ms\n", load_ms);
}

struct ConvertArguments {
  std::string in;
  std::string out;
  std::string format;  // empty: the other one
};

void run_convert(const ConvertArguments& args) {
  const Clock::time_point start = Clock::now();
  check_output_paths({{"out", args.out}}, {{"in", args.in}}, {});
  const VocabularyFormat in_format = detect_vocabulary_format(args.in);
  const VocabularyFormat out_format =
      args.format.empty() ? (in_format == VocabularyFormat::kText ? VocabularyFormat::kBinary
                                                                  : VocabularyFormat::kText)
                          : parse_vocabulary_format(args.format);
  const Vocabulary voc = load_vocabulary(args.in);
  const double load_s = seconds_since(start);
  save_vocabulary(args.out, voc, out_format);
  std::printf("vocab convert: %s (%s, %zu words, loaded in %.2f s) -> %s (%s, %ju bytes), %.2f s\n",
              args.in.c_str(), vocabulary_format_name(in_format), voc.num_words(), load_s,
              args.out.c_str(), vocabulary_format_name(out_format),
              static_cast<uintmax_t>(fs::file_size(args.out)), seconds_since(start));
}

}  // namespace

void add_vocab_command(CLI::App& app) {
  CLI::App* vocab = app.add_subcommand(
      "vocab", "Bag-of-words vocabularies: train, info, convert (text <-> binary), recall");
  vocab->require_subcommand(1);

  auto train = std::make_shared<TrainArguments>();
  CLI::App* t = vocab->add_subcommand(
      "train", "Train a vocabulary from image folders or EuRoC datasets (mav0/cam*/data)");
  t->add_option("--images", train->images, "image folders or dataset folders (one or more)")
      ->expected(1, -1);
  t->add_option("--image-list", train->image_lists,
                "text files naming one image a line (relative to the list's folder; # comments)")
      ->expected(1, -1);
  t->add_option("--max-size", train->max_size,
                "downscale (INTER_AREA) so the long side is at most this many pixels (0 = as read)")
      ->capture_default_str();
  t->add_option("--out", train->out, "output vocabulary file")->required();
  t->add_option("--k", train->k, "branching factor")->capture_default_str();
  t->add_option("--levels", train->levels, "depth L")->capture_default_str();
  t->add_option("--max-features", train->max_features, "ORB features per image")
      ->capture_default_str();
  t->add_option("--seed", train->seed, "seed of the k-means++ seeding")->capture_default_str();
  t->add_option("--format", train->format, "binary or text (ORBvoc.txt layout)")
      ->capture_default_str();
  t->add_option("--every", train->every, "use every N-th image of each folder")
      ->capture_default_str();
  t->add_option("--max-images", train->max_images,
                "at most this many images, spread evenly (0 = all)")
      ->capture_default_str();
  t->add_option("--iterations", train->max_iterations, "k-medians rounds per split at most")
      ->capture_default_str();
  t->add_option("--threads", train->threads, "worker threads (0 = all cores)")
      ->capture_default_str();
  t->callback([train]() { run_train(*train); });

  auto info_path = std::make_shared<std::string>();
  CLI::App* i =
      vocab->add_subcommand("info", "Print a vocabulary's parameters, size, weights and load time");
  i->add_option("vocabulary", *info_path,
                "vocabulary file (text or binary; default: the one the build made, docs/vocabulary.md)");
  i->callback([info_path]() {
    const VocabularyChoice choice = choose_vocabulary(*info_path, "", default_vocabulary_path());
    if (choice.path.empty()) throw Error("vocab info: " + choice.reason);
    std::printf("source:     %s\n", choice.reason.c_str());
    run_info(choice.path);
  });

  auto convert = std::make_shared<ConvertArguments>();
  CLI::App* c =
      vocab->add_subcommand("convert", "Convert a vocabulary between the text and binary formats");
  c->add_option("in", convert->in, "input vocabulary (text or binary)")->required();
  c->add_option("out", convert->out, "output file")->required();
  c->add_option("--format", convert->format, "output format (default: the other one)");
  c->callback([convert]() { run_convert(*convert); });

  add_vocab_recall_command(vocab);
}

}  // namespace geoflow::app
