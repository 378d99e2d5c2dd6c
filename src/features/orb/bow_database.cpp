#include "features/orb/bow_database.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.h"

namespace geoflow {

BowDatabase::BowDatabase(BowScoring scoring) : scoring_(scoring) {
  const int s = static_cast<int>(scoring);
  if (s < 0 || s > 5) throw Error("BowDatabase: unknown scoring type " + std::to_string(s));
  if (scoring == BowScoring::kKl)
    throw Error(
        "BowDatabase: KL is a divergence; use L1, L2, chi-square, Bhattacharyya or dot product");
}

uint32_t BowDatabase::add(const BowVector& v) {
  const uint32_t id = static_cast<uint32_t>(entries_.size());
  entries_.push_back(v);
  alive_.push_back(1);
  ++live_;
  for (const auto& [word, weight] : v) inverted_[word].push_back(Posting{id, weight});
  return id;
}

void BowDatabase::erase(uint32_t id) {
  if (!contains(id)) throw Error("BowDatabase: no entry " + std::to_string(id));
  for (const auto& entry : entries_[id]) {
    auto it = inverted_.find(entry.first);
    if (it == inverted_.end()) continue;
    std::vector<Posting>& list = it->second;
    const auto pos =
        std::lower_bound(list.begin(), list.end(), id,
                         [](const Posting& p, uint32_t value) { return p.id < value; });
    if (pos != list.end() && pos->id == id) list.erase(pos);
    if (list.empty()) inverted_.erase(it);
  }
  entries_[id].clear();
  alive_[id] = 0;
  --live_;
}

const BowVector& BowDatabase::entry(uint32_t id) const {
  if (!contains(id)) throw Error("BowDatabase: no entry " + std::to_string(id));
  return entries_[id];
}

const std::vector<BowDatabase::Posting>& BowDatabase::postings(uint32_t word) const {
  static const std::vector<Posting> kNone;
  const auto it = inverted_.find(word);
  return it == inverted_.end() ? kNone : it->second;
}

void BowDatabase::clear() {
  entries_.clear();
  alive_.clear();
  inverted_.clear();
  live_ = 0;
}

std::vector<BowDatabase::Result> BowDatabase::query(const BowVector& query, std::size_t max_results,
                                                    double min_score) const {
  std::vector<double> accumulated(entries_.size(), 0.0);
  std::vector<int> shared(entries_.size(), 0);
  std::vector<uint32_t> touched;
  for (const auto& [word, q] : query) {
    const auto it = inverted_.find(word);
    if (it == inverted_.end()) continue;
    for (const Posting& p : it->second) {
      const double w = p.weight;
      double c = 0.0;
      switch (scoring_) {
        case BowScoring::kL1:
          c = std::fabs(q - w) - std::fabs(q) - std::fabs(w);
          break;
        case BowScoring::kChiSquare:
          c = q + w != 0.0 ? q * w / (q + w) : 0.0;
          break;
        case BowScoring::kBhattacharyya:
          c = std::sqrt(q * w);
          break;
        default:
          c = q * w;
          break;  // L2, dot product
      }
      if (shared[p.id]++ == 0) touched.push_back(p.id);
      accumulated[p.id] += c;
    }
  }
  std::vector<Result> results;
  results.reserve(touched.size());
  for (uint32_t id : touched) {
    const double a = accumulated[id];
    double score = 0.0;
    switch (scoring_) {
      case BowScoring::kL1:
        score = -0.5 * a;
        break;
      case BowScoring::kL2:
        score = a >= 1.0 ? 1.0 : 1.0 - std::sqrt(1.0 - a);
        break;
      case BowScoring::kChiSquare:
        score = 2.0 * a;
        break;
      default:
        score = a;
        break;
    }
    if (score >= min_score) results.push_back(Result{id, score, shared[id]});
  }
  const auto better = [](const Result& x, const Result& y) {
    return x.score > y.score || (x.score == y.score && x.id < y.id);
  };
  const std::size_t n = std::min(max_results, results.size());
  std::partial_sort(results.begin(), results.begin() + static_cast<std::ptrdiff_t>(n),
                    results.end(), better);
  results.resize(n);
  return results;
}

}  // namespace geoflow
