#include "features/orb/vocabulary_training.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <thread>
#include <utility>

#include "common/error.h"
#include "features/orb/kmedians.h"

namespace geoflow {
namespace {

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

struct PendingNode {
  uint32_t id = 0;
  std::vector<uint32_t> members;  // indices into the flat descriptor list
};

// Runs job(i) for i in [0, count) on `threads` workers.
template <typename Job>
void parallel_for(std::size_t count, int threads, Job&& job) {
  const std::size_t workers =
      std::min<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), count);
  if (workers <= 1) {
    for (std::size_t i = 0; i < count; ++i) job(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < count; i = next++) job(i);
    });
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace

VocabularyTrainingResult train_vocabulary(const std::vector<std::vector<BinaryDescriptor>>& images,
                                          const VocabularyTrainingOptions& options) {
  if (options.branching < 2 || options.branching > 1000)
    throw Error("vocabulary training: k must be in [2, 1000]");
  if (options.levels < 1 || options.levels > 32)
    throw Error("vocabulary training: L must be in [1, 32]");
  if (options.max_iterations < 1) throw Error("vocabulary training: max_iterations must be >= 1");
  if (options.threads < 0) throw Error("vocabulary training: threads must be >= 0");
  const int threads = options.threads == 0
                          ? std::max(1, static_cast<int>(std::thread::hardware_concurrency()))
                          : options.threads;

  std::vector<BinaryDescriptor> all;
  std::vector<uint32_t> image_of;
  for (std::size_t i = 0; i < images.size(); ++i) {
    for (const BinaryDescriptor& d : images[i]) {
      all.push_back(d);
      image_of.push_back(static_cast<uint32_t>(i));
    }
  }
  if (all.empty()) throw Error("vocabulary training: the training images hold no descriptors");
  if (all.size() >= std::numeric_limits<uint32_t>::max())
    throw Error("vocabulary training: too many descriptors");

  VocabularyTrainingResult result;
  result.num_images = images.size();
  result.num_descriptors = all.size();
  std::vector<uint32_t> leaf_of(all.size(), 0);

  std::vector<VocabularyNode> nodes(1);  // the root
  std::vector<PendingNode> current(1);
  current[0].id = 0;
  current[0].members.resize(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) current[0].members[i] = static_cast<uint32_t>(i);

  KMediansOptions kmedians;
  kmedians.k = options.branching;
  kmedians.max_iterations = options.max_iterations;

  for (int level = 0; level < options.levels && !current.empty(); ++level) {
    std::vector<KMediansResult> splits(current.size());
    parallel_for(current.size(), threads, [&](std::size_t i) {
      if (current[i].members.size() > 1 || current[i].id == 0) {
        splits[i] = binary_kmedians(all, current[i].members, kmedians,
                                    splitmix64(options.seed ^ splitmix64(current[i].id)));
      }
    });
    std::vector<PendingNode> next;
    for (std::size_t i = 0; i < current.size(); ++i) {
      PendingNode& parent = current[i];
      const KMediansResult& split = splits[i];
      const bool is_root = parent.id == 0;
      if (!is_root && parent.members.size() <= 1) {
        nodes[parent.id].is_leaf = true;
        for (uint32_t m : parent.members) leaf_of[m] = parent.id;
        continue;
      }
      ++result.splits;
      if (!split.converged) ++result.unconverged_splits;
      if (!is_root && split.centres.size() < 2) {  // all descriptors equal: nothing to split
        nodes[parent.id].is_leaf = true;
        for (uint32_t m : parent.members) leaf_of[m] = parent.id;
        continue;
      }
      const uint32_t first_child = static_cast<uint32_t>(nodes.size());
      std::vector<std::vector<uint32_t>> child_members(split.centres.size());
      for (std::size_t j = 0; j < parent.members.size(); ++j) {
        child_members[static_cast<std::size_t>(split.assignment[j])].push_back(parent.members[j]);
      }
      for (std::size_t c = 0; c < split.centres.size(); ++c) {
        VocabularyNode child;
        child.parent = parent.id;
        child.descriptor = split.centres[c];
        child.is_leaf = level + 1 == options.levels;
        nodes.push_back(child);
        const uint32_t id = first_child + static_cast<uint32_t>(c);
        if (child.is_leaf) {
          for (uint32_t m : child_members[c]) leaf_of[m] = id;
        } else {
          next.push_back(PendingNode{id, std::move(child_members[c])});
        }
      }
      parent.members.clear();
      parent.members.shrink_to_fit();
    }
    current = std::move(next);
    if (options.progress) options.progress(level + 1, nodes.size());
  }
  // Nodes left pending after level L cannot exist (children at level L are leaves); any node
  // still marked inner without children was handled above.

  // Word weights from the clustering itself (transform reproduces it, see KMediansResult).
  Vocabulary vocabulary(options.branching, options.levels, options.weighting, options.scoring,
                        std::move(nodes));
  std::vector<uint32_t> images_with(vocabulary.num_words(), 0);
  std::vector<uint32_t> last_image(vocabulary.num_words(), std::numeric_limits<uint32_t>::max());
  result.training_words.resize(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    const uint32_t word = vocabulary.node_word(leaf_of[i]);
    result.training_words[i] = word;
    // Descriptors come image by image, so "a new image for this word" is a change of image.
    if (last_image[word] != image_of[i]) {
      last_image[word] = image_of[i];
      ++images_with[word];
    }
  }
  std::vector<double> weights(vocabulary.num_words(), 1.0);
  if (options.weighting == BowWeighting::kTfIdf || options.weighting == BowWeighting::kIdf) {
    const double n = static_cast<double>(images.size());
    for (std::size_t w = 0; w < weights.size(); ++w) {
      weights[w] = std::log(n / static_cast<double>(std::max<uint32_t>(images_with[w], 1)));
    }
  }
  vocabulary.set_word_weights(weights);
  result.vocabulary = std::move(vocabulary);
  return result;
}

VocabularyTrainingResult train_vocabulary(const std::vector<cv::Mat>& images,
                                          const VocabularyTrainingOptions& options) {
  std::vector<std::vector<BinaryDescriptor>> converted;
  converted.reserve(images.size());
  for (const cv::Mat& m : images) converted.push_back(binary_descriptors_from_mat(m));
  return train_vocabulary(converted, options);
}

std::vector<double> compute_idf_weights(const Vocabulary& vocabulary,
                                        const std::vector<std::vector<BinaryDescriptor>>& images) {
  if (vocabulary.empty()) throw Error("compute_idf_weights: empty vocabulary");
  std::vector<uint32_t> images_with(vocabulary.num_words(), 0);
  std::vector<char> seen(vocabulary.num_words(), 0);
  for (const auto& image : images) {
    std::fill(seen.begin(), seen.end(), 0);
    for (const BinaryDescriptor& d : image) {
      const uint32_t word = vocabulary.transform(d);
      if (!seen[word]) {
        seen[word] = 1;
        ++images_with[word];
      }
    }
  }
  const double n = static_cast<double>(images.size());
  std::vector<double> weights(vocabulary.num_words());
  for (std::size_t w = 0; w < weights.size(); ++w) {
    weights[w] = std::log(n / static_cast<double>(std::max<uint32_t>(images_with[w], 1)));
  }
  return weights;
}

}  // namespace geoflow
