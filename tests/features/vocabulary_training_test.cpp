// Vocabulary training: flat k-medians on binary descriptors (medians, seeding, recovery of
// separated clusters) and the hierarchical tree with its IDF weights.
#include "features/orb/vocabulary_training.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "common/error.h"
#include "features/orb/kmedians.h"
#include "features/orb/vocabulary.h"

namespace geoflow {
namespace {

BinaryDescriptor random_descriptor(std::mt19937_64& rng) {
  BinaryDescriptor d;
  for (auto& w : d.words) w = rng();
  return d;
}

// `flips` distinct random bits of d inverted.
BinaryDescriptor flip_bits(const BinaryDescriptor& d, int flips, std::mt19937_64& rng) {
  BinaryDescriptor out = d;
  std::vector<int> bits(256);
  for (int i = 0; i < 256; ++i) bits[i] = i;
  std::shuffle(bits.begin(), bits.end(), rng);
  for (int i = 0; i < flips; ++i) out.words[bits[i] / 64] ^= uint64_t{1} << (bits[i] % 64);
  return out;
}

std::vector<uint32_t> iota_members(std::size_t n) {
  std::vector<uint32_t> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = static_cast<uint32_t>(i);
  return m;
}

// Separated clusters: `clusters` random centres (about 128 bits apart), `per_cluster` members
// each within `noise` bits of their centre.
struct ClusteredData {
  std::vector<BinaryDescriptor> centres;
  std::vector<BinaryDescriptor> descriptors;
  std::vector<int> label;
};

ClusteredData make_clusters(int clusters, int per_cluster, int noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  ClusteredData data;
  for (int c = 0; c < clusters; ++c) data.centres.push_back(random_descriptor(rng));
  for (int i = 0; i < per_cluster; ++i) {
    for (int c = 0; c < clusters; ++c) {
      data.descriptors.push_back(flip_bits(data.centres[c], noise, rng));
      data.label.push_back(c);
    }
  }
  return data;
}

TEST(KMedians, MedianIsTheBitwiseMajorityWithTiesSet) {
  std::vector<BinaryDescriptor> d(4);
  d[0].words = {0b0111, 0, 0, 0};
  d[1].words = {0b0011, 0, 0, uint64_t{1} << 63};
  d[2].words = {0b0001, 0, 0, uint64_t{1} << 63};
  d[3].words = {0b1000, 0, 0, 0};
  // Three of them: bit0 3/3, bit1 2/3, bit2 1/3, bit 255 2/3.
  const BinaryDescriptor m3 = bitwise_median(d, {0, 1, 2});
  EXPECT_EQ(m3.words[0], 0b0011u);
  EXPECT_EQ(m3.words[3], uint64_t{1} << 63);
  // All four: bit0 3/4 set, bit1 2/4 (tie -> set), bit2 1/4, bit3 1/4, bit 255 2/4 (tie).
  const BinaryDescriptor m4 = bitwise_median(d, {0, 1, 2, 3});
  EXPECT_EQ(m4.words[0], 0b0011u);
  EXPECT_EQ(m4.words[3], uint64_t{1} << 63);
  EXPECT_EQ(bitwise_median(d, {}), BinaryDescriptor());
}

TEST(KMedians, HammingDistanceCountsDifferingBits) {
  std::mt19937_64 rng(3);
  const BinaryDescriptor a = random_descriptor(rng);
  EXPECT_EQ(hamming_distance(a, a), 0);
  for (int flips : {1, 17, 64, 200, 256})
    EXPECT_EQ(hamming_distance(a, flip_bits(a, flips, rng)), flips);
}

TEST(KMedians, RecoversSeparatedClustersExactly) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const ClusteredData data = make_clusters(10, 30, 16, 100 + seed);
    KMediansOptions options;
    options.k = 10;
    const KMediansResult result =
        binary_kmedians(data.descriptors, iota_members(data.descriptors.size()), options, seed);
    ASSERT_EQ(result.centres.size(), 10u) << "seed " << seed;
    EXPECT_TRUE(result.converged);
    // Every found cluster is exactly one true cluster, and its median is the true centre (the
    // noise flips 16 of 256 bits per member, so the bitwise majority undoes it).
    std::map<int, int> cluster_of_label;
    for (std::size_t i = 0; i < data.descriptors.size(); ++i) {
      const auto [it, inserted] = cluster_of_label.emplace(data.label[i], result.assignment[i]);
      EXPECT_EQ(it->second, result.assignment[i]) << "seed " << seed << ": true cluster split";
    }
    std::set<int> used;
    for (const auto& [label, cluster] : cluster_of_label) {
      EXPECT_TRUE(used.insert(cluster).second) << "seed " << seed << ": two true clusters merged";
      EXPECT_EQ(result.centres[static_cast<std::size_t>(cluster)],
                data.centres[static_cast<std::size_t>(label)]);
    }
  }
}

TEST(KMedians, FewDistinctDescriptorsAreTheirOwnCentres) {
  std::mt19937_64 rng(5);
  std::vector<BinaryDescriptor> d;
  for (int i = 0; i < 3; ++i) d.push_back(random_descriptor(rng));
  d.push_back(d[1]);
  d.push_back(d[0]);
  KMediansOptions options;
  options.k = 4;
  const KMediansResult r = binary_kmedians(d, iota_members(d.size()), options, 1);
  ASSERT_EQ(r.centres.size(), 3u);
  EXPECT_EQ(r.centres[0], d[0]);
  EXPECT_EQ(r.centres[1], d[1]);
  EXPECT_EQ(r.centres[2], d[2]);
  EXPECT_EQ(r.assignment, (std::vector<int>{0, 1, 2, 1, 0}));
  // More copies than k but only 2 distinct values: the seeding stops at 2 centres.
  std::vector<BinaryDescriptor> copies(20, d[0]);
  for (int i = 0; i < 10; ++i) copies.push_back(d[2]);
  options.k = 3;
  const KMediansResult c = binary_kmedians(copies, iota_members(copies.size()), options, 9);
  EXPECT_EQ(c.centres.size(), 2u);
}

TEST(KMedians, AssignmentIsTheFirstNearestCentreAndDeterministic) {
  std::mt19937_64 rng(11);
  std::vector<BinaryDescriptor> d;
  for (int i = 0; i < 500; ++i) d.push_back(random_descriptor(rng));
  KMediansOptions options;
  options.k = 7;
  options.max_iterations = 3;  // not converged: the final assignment must still be nearest
  const KMediansResult a = binary_kmedians(d, iota_members(d.size()), options, 42);
  const KMediansResult b = binary_kmedians(d, iota_members(d.size()), options, 42);
  EXPECT_EQ(a.assignment, b.assignment);
  ASSERT_EQ(a.centres.size(), b.centres.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    int best = 0;
    for (std::size_t c = 1; c < a.centres.size(); ++c) {
      if (hamming_distance(d[i], a.centres[c]) <
          hamming_distance(d[i], a.centres[static_cast<std::size_t>(best)])) {
        best = static_cast<int>(c);
      }
    }
    EXPECT_EQ(a.assignment[i], best);
  }
}

// Two-level structure: 4 groups of 4 clusters; sub-centres 30 bits from their group centre,
// members 4 bits from their sub-centre.
TEST(VocabularyTraining, HierarchyRecoversTwoLevelClusters) {
  std::mt19937_64 rng(21);
  std::vector<std::vector<BinaryDescriptor>> images(20);
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>>
      members;  // (group, sub) -> (image, row)
  std::vector<BinaryDescriptor> sub_centres;
  std::vector<std::pair<int, int>> sub_label;
  for (int g = 0; g < 4; ++g) {
    const BinaryDescriptor group = random_descriptor(rng);
    for (int s = 0; s < 4; ++s) {
      sub_centres.push_back(flip_bits(group, 30, rng));
      sub_label.emplace_back(g, s);
    }
  }
  for (int image = 0; image < 20; ++image) {
    for (std::size_t s = 0; s < sub_centres.size(); ++s) {
      for (int r = 0; r < 3; ++r) {
        members[sub_label[s]].emplace_back(image, static_cast<int>(images[image].size()));
        images[image].push_back(flip_bits(sub_centres[s], 4, rng));
      }
    }
  }
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 2;
  options.seed = 7;
  const VocabularyTrainingResult trained = train_vocabulary(images, options);
  const Vocabulary& voc = trained.vocabulary;
  ASSERT_EQ(voc.num_words(), 16u);
  EXPECT_EQ(voc.num_nodes(), 1u + 4u + 16u);
  EXPECT_EQ(trained.num_descriptors, 20u * 16u * 3u);
  // Each true sub-cluster lands in exactly one word, each group under one level-1 node, and no
  // two share: the tree is the true hierarchy.
  std::set<uint32_t> words, groups_seen;
  std::map<int, uint32_t> group_node;
  for (const auto& [label, list] : members) {
    std::set<uint32_t> w;
    for (const auto& [image, row] : list) {
      uint32_t level1 = 0;
      w.insert(voc.transform(images[image][row], 1, &level1));
      const auto [it, inserted] = group_node.emplace(label.first, level1);
      EXPECT_EQ(it->second, level1);
    }
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(words.insert(*w.begin()).second);
    const uint32_t leaf = voc.word_node(*w.begin());
    EXPECT_EQ(voc.node_level(leaf), 2);
    EXPECT_EQ(voc.node(leaf).descriptor,
              sub_centres[static_cast<std::size_t>(label.first * 4 + label.second)]);
  }
  for (const auto& [group, node] : group_node) EXPECT_TRUE(groups_seen.insert(node).second);
  // Every word is in all 20 images: idf ln(20/20) = 0 for all of them (all stop words).
  for (uint32_t w = 0; w < voc.num_words(); ++w) EXPECT_EQ(voc.word_weight(w), 0.0);
}

TEST(VocabularyTraining, TransformPutsEveryTrainingDescriptorInItsOwnLeaf) {
  std::mt19937_64 rng(31);
  std::vector<std::vector<BinaryDescriptor>> images(12);
  for (auto& image : images) {
    for (int i = 0; i < 150; ++i) image.push_back(random_descriptor(rng));
  }
  VocabularyTrainingOptions options;
  options.branching = 5;
  options.levels = 4;
  options.seed = 3;
  options.max_iterations = 8;  // some splits stop unconverged; the property must hold anyway
  const VocabularyTrainingResult trained = train_vocabulary(images, options);
  const Vocabulary& voc = trained.vocabulary;
  std::size_t i = 0, singletons = 0;
  std::map<uint32_t, int> count;
  for (uint32_t w : trained.training_words) ++count[w];
  for (const auto& image : images) {
    for (const BinaryDescriptor& d : image) {
      const uint32_t word = voc.transform(d);
      EXPECT_EQ(word, trained.training_words[i]) << "descriptor " << i;
      if (count[word] == 1) {
        ++singletons;
        EXPECT_EQ(voc.node(voc.word_node(word)).descriptor,
                  d);  // a one-member leaf is that descriptor
      }
      ++i;
    }
  }
  EXPECT_GT(singletons, 0u);
  EXPECT_LE(voc.num_words(), 625u);
  EXPECT_GT(voc.num_words(), 300u);
  for (uint32_t w = 0; w < voc.num_words(); ++w) EXPECT_LE(voc.node_level(voc.word_node(w)), 4);
}

TEST(VocabularyTraining, IdfWeightsFollowDocumentFrequency) {
  // Word A in all 8 images (idf 0: a stop word), B in 4 (ln 2), C in 1 (ln 8), D in 2 (ln 4).
  std::mt19937_64 rng(41);
  std::vector<BinaryDescriptor> centre;
  for (int c = 0; c < 4; ++c) centre.push_back(random_descriptor(rng));
  const int in_images[4] = {8, 4, 1, 2};
  std::vector<std::vector<BinaryDescriptor>> images(8);
  for (int c = 0; c < 4; ++c) {
    for (int image = 0; image < in_images[c]; ++image) {
      for (int r = 0; r < 5; ++r) images[image].push_back(flip_bits(centre[c], 6, rng));
    }
  }
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 1;
  const VocabularyTrainingResult trained = train_vocabulary(images, options);
  const Vocabulary& voc = trained.vocabulary;
  ASSERT_EQ(voc.num_words(), 4u);
  for (int c = 0; c < 4; ++c) {
    const uint32_t w = voc.transform(centre[c]);
    EXPECT_NEAR(voc.word_weight(w), std::log(8.0 / in_images[c]), 1e-12) << "cluster " << c;
  }
  // The independent route (transform every descriptor) agrees.
  const std::vector<double> idf = compute_idf_weights(voc, images);
  for (uint32_t w = 0; w < voc.num_words(); ++w) EXPECT_NEAR(idf[w], voc.word_weight(w), 1e-12);

  // TF-IDF vector of an image with 3 x B and 1 x C (A is a stop word and drops out):
  // B: 3 ln2, C: ln8 = 3 ln2 -> L1-normalised 0.5 / 0.5.
  std::vector<BinaryDescriptor> query = {centre[0], centre[1], centre[1],
                                         centre[1], centre[2], centre[0]};
  BowVector bow;
  BowFeatureIndex direct;
  voc.transform(query, &bow, &direct, 1);
  ASSERT_EQ(bow.size(), 2u);
  EXPECT_NEAR(bow.at(voc.transform(centre[1])), 0.5, 1e-12);
  EXPECT_NEAR(bow.at(voc.transform(centre[2])), 0.5, 1e-12);
  // Direct index one level up from the leaves of a 1-level tree is the root, holding every row
  // except the stop-word ones.
  ASSERT_EQ(direct.size(), 1u);
  EXPECT_EQ(direct.begin()->first, 0u);
  EXPECT_EQ(direct.begin()->second, (std::vector<int>{1, 2, 3, 4}));
}

TEST(VocabularyTraining, ResultDoesNotDependOnThreadCountButOnSeed) {
  const ClusteredData data = make_clusters(30, 30, 40, 77);
  std::vector<std::vector<BinaryDescriptor>> images(10);
  for (std::size_t i = 0; i < data.descriptors.size(); ++i)
    images[i % 10].push_back(data.descriptors[i]);
  VocabularyTrainingOptions options;
  options.branching = 4;
  options.levels = 3;
  options.seed = 5;
  options.threads = 1;
  const VocabularyTrainingResult one = train_vocabulary(images, options);
  options.threads = 3;
  const VocabularyTrainingResult three = train_vocabulary(images, options);
  ASSERT_EQ(one.vocabulary.num_nodes(), three.vocabulary.num_nodes());
  for (uint32_t i = 0; i < one.vocabulary.num_nodes(); ++i) {
    EXPECT_EQ(one.vocabulary.node(i).parent, three.vocabulary.node(i).parent);
    EXPECT_EQ(one.vocabulary.node(i).descriptor, three.vocabulary.node(i).descriptor);
    EXPECT_EQ(one.vocabulary.node(i).weight, three.vocabulary.node(i).weight);
  }
  options.seed = 6;
  const VocabularyTrainingResult other = train_vocabulary(images, options);
  bool differs = other.vocabulary.num_nodes() != one.vocabulary.num_nodes();
  for (uint32_t i = 1; !differs && i < one.vocabulary.num_nodes(); ++i) {
    differs = other.vocabulary.node(i).descriptor != one.vocabulary.node(i).descriptor;
  }
  EXPECT_TRUE(differs);
}

TEST(VocabularyTraining, RejectsBadInput) {
  VocabularyTrainingOptions options;
  EXPECT_THROW(train_vocabulary(std::vector<std::vector<BinaryDescriptor>>{{}, {}}, options),
               Error);
  std::mt19937_64 rng(1);
  std::vector<std::vector<BinaryDescriptor>> images = {
      {random_descriptor(rng), random_descriptor(rng)}};
  options.branching = 1;
  EXPECT_THROW(train_vocabulary(images, options), Error);
  options.branching = 10;
  options.levels = 0;
  EXPECT_THROW(train_vocabulary(images, options), Error);
  EXPECT_THROW(
      train_vocabulary(std::vector<cv::Mat>{cv::Mat(3, 16, CV_8U)}, VocabularyTrainingOptions()),
      Error);
}

}  // namespace
}  // namespace geoflow
