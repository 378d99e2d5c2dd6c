// A database of images' bag-of-words vectors with an inverted index (word -> images holding it):
// add, erase, and query the top N by score. The place-recognition keyframe database builds on it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "features/orb/bow_vector.h"

namespace geoflow {

class BowDatabase {
 public:
  struct Result {
    uint32_t id = 0;       // as returned by add()
    double score = 0.0;    // bow_score(scoring, query, entry)
    int shared_words = 0;  // words the query and the entry both hold
  };
  struct Posting {
    uint32_t id = 0;
    double weight = 0.0;
  };

  // Throws Error for KL (a divergence, not a similarity to rank by).
  explicit BowDatabase(BowScoring scoring = BowScoring::kL1);

  BowScoring scoring() const { return scoring_; }
  // Stores a vector (normalised as the scoring expects, e.g. by Vocabulary::transform); ids
  // count up from 0 and are never reused.
  uint32_t add(const BowVector& v);
  // Removes an entry; throws Error for an unknown or already erased id.
  void erase(uint32_t id);
  bool contains(uint32_t id) const { return id < entries_.size() && alive_[id]; }
  std::size_t size() const { return live_; }
  // Throws Error for an unknown or erased id.
  const BowVector& entry(uint32_t id) const;
  // Entries holding `word`, in id order (empty for an unknown word).
  const std::vector<Posting>& postings(uint32_t word) const;
  void clear();

  // The best `max_results` entries sharing at least one word with the query, by score, best
  // first (ties by id); entries scoring below min_score are left out. Only the inverted lists
  // of the query's words are visited. Entries with no shared word (score 0) never appear.
  std::vector<Result> query(const BowVector& query, std::size_t max_results,
                            double min_score = 0.0) const;

 private:
  BowScoring scoring_;
  std::vector<BowVector> entries_;
  std::vector<char> alive_;
  std::size_t live_ = 0;
  std::unordered_map<uint32_t, std::vector<Posting>> inverted_;  // word -> postings in id order
};

}  // namespace geoflow
