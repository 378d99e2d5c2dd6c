#include "features/orb/bow_vector.h"

#include <cfloat>
#include <cmath>

#include "common/error.h"

namespace geoflow {

const char* bow_weighting_name(BowWeighting weighting) {
  switch (weighting) {
    case BowWeighting::kTfIdf:
      return "tf-idf";
    case BowWeighting::kTf:
      return "tf";
    case BowWeighting::kIdf:
      return "idf";
    case BowWeighting::kBinary:
      return "binary";
  }
  return "unknown";
}

const char* bow_scoring_name(BowScoring scoring) {
  switch (scoring) {
    case BowScoring::kL1:
      return "L1";
    case BowScoring::kL2:
      return "L2";
    case BowScoring::kChiSquare:
      return "chi-square";
    case BowScoring::kKl:
      return "KL";
    case BowScoring::kBhattacharyya:
      return "Bhattacharyya";
    case BowScoring::kDotProduct:
      return "dot-product";
  }
  return "unknown";
}

int bow_scoring_norm(BowScoring scoring) {
  switch (scoring) {
    case BowScoring::kL2:
      return 2;
    case BowScoring::kDotProduct:
      return 0;
    default:
      return 1;
  }
}

void normalize_bow(BowVector* v, int norm) {
  if (norm != 1 && norm != 2) return;
  double sum = 0.0;
  for (const auto& [word, w] : *v) sum += norm == 1 ? std::fabs(w) : w * w;
  if (norm == 2) sum = std::sqrt(sum);
  if (!(sum > 0.0)) return;
  for (auto& entry : *v) entry.second /= sum;
}

double bow_kl_log_epsilon() { return std::log(DBL_EPSILON); }

namespace {

// Calls f(a_i, b_i) for every word both vectors hold (both are sorted by word id).
template <typename F>
void for_common_words(const BowVector& a, const BowVector& b, F&& f) {
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first == ib->first) {
      f(ia->second, ib->second);
      ++ia;
      ++ib;
    } else if (ia->first < ib->first) {
      ia = a.lower_bound(ib->first);
    } else {
      ib = b.lower_bound(ia->first);
    }
  }
}

}  // namespace

double bow_l1_score(const BowVector& a, const BowVector& b) {
  // |a - b|_1 = |a|_1 + |b|_1 + sum over common words (|a_i - b_i| - |a_i| - |b_i|) and
  // |a|_1 = |b|_1 = 1, so only the common words need visiting (Nister & Stewenius 2006).
  double common = 0.0;
  for_common_words(
      a, b, [&](double x, double y) { common += std::fabs(x - y) - std::fabs(x) - std::fabs(y); });
  return -0.5 * common;
}

double bow_score(BowScoring scoring, const BowVector& a, const BowVector& b) {
  double s = 0.0;
  switch (scoring) {
    case BowScoring::kL1:
      return bow_l1_score(a, b);
    case BowScoring::kL2:
      for_common_words(a, b, [&](double x, double y) { s += x * y; });
      return s >= 1.0 ? 1.0 : 1.0 - std::sqrt(1.0 - s);
    case BowScoring::kChiSquare:
      for_common_words(a, b, [&](double x, double y) {
        if (x + y != 0.0) s += x * y / (x + y);
      });
      return 2.0 * s;
    case BowScoring::kBhattacharyya:
      for_common_words(a, b, [&](double x, double y) { s += std::sqrt(x * y); });
      return s;
    case BowScoring::kDotProduct:
      for_common_words(a, b, [&](double x, double y) { s += x * y; });
      return s;
    case BowScoring::kKl: {
      // Every word of a counts; where b lacks it, b's weight is taken as DBL_EPSILON.
      const double log_eps = bow_kl_log_epsilon();
      for (const auto& [word, x] : a) {
        if (x == 0.0) continue;
        const auto it = b.find(word);
        if (it != b.end() && it->second != 0.0) {
          s += x * std::log(x / it->second);
        } else {
          s += x * (std::log(x) - log_eps);
        }
      }
      return s;
    }
  }
  throw Error("bow_score: unknown scoring type " + std::to_string(static_cast<int>(scoring)));
}

}  // namespace geoflow
