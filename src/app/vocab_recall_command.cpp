// `geoflow vocab recall`: place-recognition recall of a vocabulary on a saved map (every
// keyframe queries the earlier ones) with the fixed, adapted and re-weighted vocabularies.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "app/dataset_setup.h"
#include "app/map_vocabulary_choice.h"
#include "app/default_vocabulary.h"
#include "common/error.h"
#include "io/trajectory.h"
#include "loop/place_recall.h"
#include "map/map_io.h"

namespace geoflow::app {
namespace {

struct RecallArguments {
  std::string map;
  std::string dataset;
  std::string config;
  std::string vocabulary;
  std::string ground_truth = "map";
  std::string variants = "fixed,adapted,reweighted";
  double distance_m = 1.0;
  double angle_deg = 30.0;
  double exclude_recent_s = 3.0;
  double descriptors_per_word = 8.0;
  std::size_t min_keyframes = 16;
  int max_levels = 6;
  uint64_t seed = 1;
};

std::vector<RecallVocabulary> parse_variants(const std::string& text) {
  std::vector<RecallVocabulary> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item == "fixed") out.push_back(RecallVocabulary::kFixed);
    else if (item == "adapted") out.push_back(RecallVocabulary::kAdapted);
    else if (item == "reweighted") out.push_back(RecallVocabulary::kReweighted);
    else throw Error("vocab recall: --variants takes fixed, adapted, reweighted; got '" + item + "'");
  }
  if (out.empty()) throw Error("vocab recall: --variants is empty");
  return out;
}

void run_recall(const RecallArguments& args) {
  const auto variants = parse_variants(args.variants);
  if (!(args.distance_m > 0) || !(args.angle_deg > 0) || !(args.exclude_recent_s >= 0))
    throw Error("vocab recall: --distance and --angle must be > 0, --exclude-recent >= 0");
  ConfiguredDataset setup = open_configured_dataset({args.dataset, "", "", args.config}, [](SystemConfig*) {});
  LoadedMap file = load_map_with_vocabulary(args.map, setup.sensors.rig);
  const ChosenVocabulary chosen = vocabulary_for_map(args.map, file.vocabulary, args.vocabulary,
                                                     setup.config.loop.vocabulary, default_vocabulary_path());
  if (!chosen.vocabulary) throw Error("vocab recall needs a vocabulary: " + chosen.reason);
  std::fprintf(stderr, "vocab recall: %s\n", chosen.reason.c_str());

  std::vector<KeyFrame> keyframes;
  for (const KeyFrame* kf : good_keyframes(*file.map)) keyframes.push_back(*kf);
  std::sort(keyframes.begin(), keyframes.end(), [](const KeyFrame& a, const KeyFrame& b) { return a.t_ns < b.t_ns; });
  std::vector<SE3> truth;
  std::size_t dropped = 0;
  if (args.ground_truth == "map") {
    for (const KeyFrame& kf : keyframes) truth.push_back(kf.T_w_b);
  } else {
    const Trajectory gt = read_trajectory(args.ground_truth);
    std::vector<KeyFrame> kept;
    for (KeyFrame& kf : keyframes) {
      SE3 pose;
      // 20 ms: TUM's motion capture runs at 100 Hz, the simulator's truth at the frame times.
      if (!interpolate_pose(gt, kf.t_ns, 20'000'000, &pose)) {
        ++dropped;
        continue;
      }
      truth.push_back(pose);
      kept.push_back(std::move(kf));
    }
    keyframes = std::move(kept);
  }
  if (keyframes.empty()) throw InputError(args.map, "no keyframe has a ground-truth pose");

  PlaceRecallOptions o;
  o.max_distance_m = args.distance_m;
  o.max_angle_deg = args.angle_deg;
  o.exclude_recent_ns = static_cast<int64_t>(args.exclude_recent_s * 1e9);
  o.adaptation.descriptors_per_word = args.descriptors_per_word;
  o.adaptation.min_keyframes = args.min_keyframes;
  o.adaptation.max_levels = args.max_levels;
  o.adaptation.seed = args.seed;
  std::printf("map %s: %zu keyframes (%zu without ground truth left out), ground truth %s\n", args.map.c_str(),
              keyframes.size(), dropped, args.ground_truth.c_str());
  std::printf("true match: within %.2f m and %.1f deg; database: keyframes at least %.1f s older\n",
              args.distance_m, args.angle_deg, args.exclude_recent_s);
  std::printf("%-11s %8s %10s %9s %9s %9s\n", "variant", "queries", "true-in-db", "recall@1", "recall@5",
              "prec@1");
  for (RecallVocabulary v : variants) {
    const PlaceRecallResult r = measure_place_recall(keyframes, truth, *chosen.vocabulary, v, o);
    std::printf("%-11s %8zu %10zu %9.3f %9.3f %9.3f\n", recall_vocabulary_name(v), r.queries, r.with_true_match,
                r.recall_at_1(), r.recall_at_n(), r.precision_at_1());
    for (const VocabularyAdaptation& t : r.retrainings) {
      std::printf("  retrain at %zu keyframes: %zu descriptors, L %d, %zu words, %.0f ms train, %.0f ms re-index\n",
                  t.keyframes, t.descriptors, t.levels, t.words, t.train_ms, t.reindex_ms);
    }
    std::fflush(stdout);
  }
}

}  // namespace

void add_vocab_recall_command(CLI::App* vocab) {
  auto args = std::make_shared<RecallArguments>();
  CLI::App* r = vocab->add_subcommand(
      "recall", "Place-recognition recall on a saved map: default vs adapted vocabulary (docs/vocabulary.md)");
  r->add_option("--map", args->map, "map saved by geoflow run --save-map")->required();
  r->add_option("--dataset", args->dataset, "the dataset the map was built from (its rig)")->required();
  r->add_option("--config", args->config, "the run's configuration");
  r->add_option("--vocabulary", args->vocabulary, "vocabulary (default: the map's own, then as geoflow run)");
  r->add_option("--ground-truth", args->ground_truth,
                "TUM or EuRoC ground truth, or 'map' for the map's own keyframe poses")
      ->capture_default_str();
  r->add_option("--variants", args->variants, "comma list of fixed, adapted, reweighted")->capture_default_str();
  r->add_option("--distance", args->distance_m, "true match: metres")->capture_default_str();
  r->add_option("--angle", args->angle_deg, "true match: degrees of relative rotation")->capture_default_str();
  r->add_option("--exclude-recent", args->exclude_recent_s, "seconds of the query's past kept out of its database")
      ->capture_default_str();
  r->add_option("--descriptors-per-word", args->descriptors_per_word, "adapted depth rule (docs/vocabulary.md)")
      ->capture_default_str();
  r->add_option("--min-keyframes", args->min_keyframes, "first retraining, then at doublings")->capture_default_str();
  r->add_option("--max-levels", args->max_levels, "adapted tree depth at most")->capture_default_str();
  r->add_option("--seed", args->seed, "training seed")->capture_default_str();
  r->callback([args]() { run_recall(*args); });
}

}  // namespace geoflow::app
