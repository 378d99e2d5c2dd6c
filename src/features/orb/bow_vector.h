// Bag-of-words vectors (word id -> weight), the direct index (node id -> keypoint indices), the
// weighting and scoring schemes of DBoW2 (same numbering as its files) and the scores.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace geoflow {

// The same types as GlobalDescriptor::bow and ::bow_features (features/feature_types.h).
using BowVector = std::map<uint32_t, double>;
using BowFeatureIndex = std::map<uint32_t, std::vector<int>>;

// How a word's contribution is weighted; the values are DBoW2's (the 4th number of an ORBvoc.txt
// header). TF-IDF: idf of the word per occurrence (then normalised, which makes it tf * idf).
enum class BowWeighting { kTfIdf = 0, kTf = 1, kIdf = 2, kBinary = 3 };

// How two vectors are compared; the values are DBoW2's (the 3rd number of the header). All but
// KL are similarities in [0, 1] for normalised vectors (1 = identical); KL is a divergence.
enum class BowScoring {
  kL1 = 0,
  kL2 = 1,
  kChiSquare = 2,
  kKl = 3,
  kBhattacharyya = 4,
  kDotProduct = 5
};

const char* bow_weighting_name(BowWeighting weighting);
const char* bow_scoring_name(BowScoring scoring);

// Which norm a scoring wants its vectors normalised with: 1 (L1), 2 (L2) or 0 (none).
int bow_scoring_norm(BowScoring scoring);

// Scales v to unit L1 (norm 1) or L2 (norm 2) length; norm 0 or an all-zero vector: unchanged.
void normalize_bow(BowVector* v, int norm);

// DBoW2's scores of two vectors (normalised as bow_scoring_norm says):
//   L1: 1 - 0.5 * |a - b|_1            L2: 1 - sqrt(1 - a.b)      (identical 1, disjoint 0)
//   chi-square: 2 * sum a_i b_i / (a_i + b_i)    Bhattacharyya: sum sqrt(a_i b_i)
//   dot product: a.b      KL: sum_i a_i log(a_i / b_i), with b_i = DBL_EPSILON where b lacks
//   word i (0 = identical, grows with the difference).
double bow_score(BowScoring scoring, const BowVector& a, const BowVector& b);

// The L1 score alone (the one ORB-SLAM uses): 1 - 0.5 * |a - b|_1 for L1-normalised a and b.
double bow_l1_score(const BowVector& a, const BowVector& b);

// log(DBL_EPSILON): the weight KL gives a word missing from the second vector.
double bow_kl_log_epsilon();

}  // namespace geoflow
