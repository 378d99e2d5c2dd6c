// Bag-of-words vocabulary timings: transform of 500 ORB descriptors (BoW vector + direct index)
// with a full k = 10, L = 6 tree (1M words, random node descriptors: training one that size
// takes too long here) and with a k = 10, L = 5 tree trained on ORB descriptors of synthetic
// images; training itself; binary and text load/save of the 1M-word tree; a database query.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../tests/features/feature_test_images.h"
#include "features/orb/bow_database.h"
#include "features/orb/orb_extractor.h"
#include "features/orb/vocabulary.h"
#include "features/orb/vocabulary_io.h"
#include "features/orb/vocabulary_training.h"

namespace geoflow {
namespace {

BinaryDescriptor random_descriptor(std::mt19937_64& rng) {
  BinaryDescriptor d;
  for (auto& w : d.words) w = rng();
  return d;
}

// A complete tree of branching k and depth L with random node descriptors and idf-like weights.
Vocabulary random_vocabulary(int k, int levels, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> idf(0.5, 8.0);
  std::vector<VocabularyNode> nodes(1);
  std::size_t level_begin = 0, level_end = 1;
  for (int level = 1; level <= levels; ++level) {
    for (std::size_t parent = level_begin; parent < level_end; ++parent) {
      for (int c = 0; c < k; ++c) {
        VocabularyNode node;
        node.parent = static_cast<uint32_t>(parent);
        node.is_leaf = level == levels;
        node.descriptor = random_descriptor(rng);
        node.weight = node.is_leaf ? idf(rng) : 0.0;
        nodes.push_back(node);
      }
    }
    level_begin = level_end;
    level_end = nodes.size();
  }
  return Vocabulary(k, levels, BowWeighting::kTfIdf, BowScoring::kL1, std::move(nodes));
}

const Vocabulary& million_word_vocabulary() {
  static const Vocabulary* v = new Vocabulary(random_vocabulary(10, 6, 1));
  return *v;
}

cv::Mat orb_descriptors(uint64_t seed, int count) {
  OrbOptions options;
  options.max_keypoints = count;
  const OrbExtractor extractor(options);
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;
  extractor.extract(test::make_textured_image(752, 480, seed), cv::Mat(), &keypoints, &descriptors);
  return descriptors;
}

std::vector<std::vector<BinaryDescriptor>> training_images() {
  std::vector<std::vector<BinaryDescriptor>> images;
  for (int i = 0; i < 40; ++i)
    images.push_back(binary_descriptors_from_mat(orb_descriptors(100 + i, 1000)));
  return images;
}

const Vocabulary& trained_vocabulary() {
  static const Vocabulary* v = [] {
    VocabularyTrainingOptions options;
    options.branching = 10;
    options.levels = 5;
    return new Vocabulary(train_vocabulary(training_images(), options).vocabulary);
  }();
  return *v;
}

void transform_bench(benchmark::State& state, const Vocabulary& vocabulary) {
  const cv::Mat descriptors = orb_descriptors(7, 500);
  BowVector bow;
  BowFeatureIndex direct;
  for (auto _ : state) {
    vocabulary.transform(descriptors, &bow, &direct, 4);
    benchmark::DoNotOptimize(bow.size());
  }
  state.counters["descriptors"] = descriptors.rows;
  state.counters["words"] = static_cast<double>(vocabulary.num_words());
  state.counters["bow_entries"] = static_cast<double>(bow.size());
  state.counters["direct_nodes"] = static_cast<double>(direct.size());
}

void BM_Transform500_k10L6_RandomTree(benchmark::State& state) {
  transform_bench(state, million_word_vocabulary());
}
BENCHMARK(BM_Transform500_k10L6_RandomTree)->Unit(benchmark::kMicrosecond);

void BM_Transform500_k10L5_Trained(benchmark::State& state) {
  transform_bench(state, trained_vocabulary());
}
BENCHMARK(BM_Transform500_k10L5_Trained)->Unit(benchmark::kMicrosecond);

void BM_Train_k10L5_40kOrbDescriptors(benchmark::State& state) {
  const auto images = training_images();
  VocabularyTrainingOptions options;
  options.branching = 10;
  options.levels = 5;
  options.threads = static_cast<int>(state.range(0));
  std::size_t words = 0;
  for (auto _ : state) {
    words = train_vocabulary(images, options).vocabulary.num_words();
  }
  state.counters["words"] = static_cast<double>(words);
}
BENCHMARK(BM_Train_k10L5_40kOrbDescriptors)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("geoflow_vocabulary_bench_" + name)).string();
}

void BM_BinaryLoad_1MWords(benchmark::State& state) {
  const std::string path = temp_file("1m.bin");
  save_vocabulary_binary(path, million_word_vocabulary());
  for (auto _ : state) {
    const Vocabulary v = load_vocabulary_binary(path);
    benchmark::DoNotOptimize(v.num_words());
  }
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}
BENCHMARK(BM_BinaryLoad_1MWords)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_BinarySave_1MWords(benchmark::State& state) {
  const std::string path = temp_file("1m_save.bin");
  for (auto _ : state) save_vocabulary_binary(path, million_word_vocabulary());
  std::filesystem::remove(path);
}
BENCHMARK(BM_BinarySave_1MWords)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_TextLoad_1MWords(benchmark::State& state) {
  const std::string path = temp_file("1m.txt");
  save_vocabulary_text(path, million_word_vocabulary());
  for (auto _ : state) {
    const Vocabulary v = load_vocabulary_text(path);
    benchmark::DoNotOptimize(v.num_words());
  }
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}
BENCHMARK(BM_TextLoad_1MWords)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_DatabaseQuery(benchmark::State& state) {
  const Vocabulary& vocabulary = million_word_vocabulary();
  BowDatabase database;
  std::mt19937_64 rng(3);
  const int entries = static_cast<int>(state.range(0));
  for (int i = 0; i < entries; ++i) {
    std::vector<BinaryDescriptor> d;
    for (int j = 0; j < 500; ++j) d.push_back(random_descriptor(rng));
    BowVector v;
    vocabulary.transform(d, &v);
    database.add(v);
  }
  BowVector query;
  vocabulary.transform(orb_descriptors(9, 500), &query);
  for (auto _ : state) {
    const auto results = database.query(query, 10);
    benchmark::DoNotOptimize(results.data());
  }
}
BENCHMARK(BM_DatabaseQuery)
    ->ArgName("entries")
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace geoflow

BENCHMARK_MAIN();
