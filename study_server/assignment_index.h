// The assignment counts of a study in memory, so that creating a HIT does not scan the
// database: per trial stimulus, COUNT = valid answers + unanswered items of active HITs
// that have not expired (expires_at_ms > now), exactly what StudyStore's ASSIGNMENT rule
// counts in SQL.
//
// IN STEP WITH THE DATABASE  Only StudyStore changes it, under its mutex, inside the
// transaction that writes the same rows; when such a transaction does not commit, the store
// reloads the index from the database (Load). A restarted server (kill -9 included) builds
// it from the database, so it is always what is durable.
// TIME  Expiry is evaluated at the `now` of each Pick; HITs that have lapsed leave the index
// for good (the store refuses answers to them), as time is assumed not to run backwards.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "study_server/answer_writer_state.h"
#include "study_server/sqlite_database.h"

namespace percal::study_server {

class AssignmentIndex {
 public:
  // Rebuilds everything from the valid answers and the unanswered items of active HITs, with
  // their expiry, as `writer_state` (loaded first, from the same tables) has them.
  void Load(Database& db, const AnswerWriterState& writer_state);

  // Up to `n` trial stimuli with the lowest COUNT below `target` at time `now`, none of them in
  // `exclude`; ties are broken at random with `rng`.
  std::vector<std::string> Pick(size_t n, int64_t target, int64_t now, const std::unordered_set<std::string>& exclude,
                                std::mt19937_64& rng);

  // Up to `n` sentinels not in `exclude`, at random.
  std::vector<std::string> PickSentinels(size_t n, const std::unordered_set<std::string>& exclude, std::mt19937_64& rng) const;

  // A new active HIT with these items (sentinels and unknown ids are ignored).
  void HitCreated(const std::string& hit_id, int64_t expires_at_ms, const std::vector<std::string>& stimulus_ids);
  // One item of an active HIT was answered: it stops being in flight and counts as an answer
  // if `valid`. The HIT now expires at `expires_at_ms`, or leaves the index if `hit_done`.
  void Answered(const std::string& hit_id, const std::string& stimulus_id, bool valid, int64_t expires_at_ms, bool hit_done);
  // `n` valid answers of a stimulus became invalid (flagged or rejected).
  void Invalidated(const std::string& stimulus_id, int64_t n);

  // COUNT of every trial stimulus at time `now` (tests and checks).
  std::map<std::string, int64_t> Counts(int64_t now);

 private:
  struct ActiveHit {
    int64_t expires_at_ms = 0;
    // Its key in expiry_: an answer extends expires_at_ms without touching the set; Expire()
    // re-queues a HIT whose key has passed but whose expiry has not.
    int64_t queued_ms = 0;
    std::vector<int> unanswered;  // trial indices, one per unanswered item
  };
  void Expire(int64_t now);
  void Forget(const std::string& hit_id);
  int IndexOf(const std::string& stimulus_id) const;

  std::vector<std::string> sentinels_;
  std::vector<std::string> ids_;          // trial stimuli
  std::unordered_map<std::string, int> index_;
  std::vector<int64_t> count_;            // COUNT per trial index
  std::unordered_map<std::string, ActiveHit> hits_;
  std::set<std::pair<int64_t, std::string>> expiry_;  // (queued_ms, hit id) of hits_
};

}  // namespace percal::study_server
