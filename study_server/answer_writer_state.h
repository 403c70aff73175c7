// What the answer writer needs to accept an answer and decide its flags, kept in memory so
// that committing an answer runs only writes: per HIT its participant, progress, expiry and
// items (the stimulus, ground-truth side and kind at each position), per participant the
// resume secret, the rejection state, sentinel tallies and the times of their failed
// sentinels, and the index of stored client_answer_ids (64-bit hash -> answer row: the row
// confirms a hit, a miss is certain). Since schema 8 this index is the only one: the database
// has no UNIQUE index on client_answer_id (it cost a random B-tree leaf per answer at COMMIT),
// so every answer must go through CommitOne's lookup, which holds the ids unique.
// Since schema 9 the answers table has no index at all besides its row id (UNIQUE(hit_id,
// position) cost a random B-tree leaf per answer at COMMIT): what its readers looked up by
// HIT is here too. Each participant's answers are listed (row, time, HIT, whether the burst
// flag is on it), so a failed sentinel finds the HIT's answers and the burst window's, and a
// rejection the participant's, without a query; a HIT's progress is its count of answers
// (they come in position order, which CommitOne holds: that order is the uniqueness of
// (hit_id, position)), and its expiry the later of the reservation and hit_timeout after the
// last one (HitExpirySql's rule).
//
// IN STEP WITH THE DATABASE  As AssignmentIndex: only StudyStore changes it, under its
// mutex, inside the transaction that writes the same rows; when such a transaction does not
// commit the store rebuilds it (Load). Every statement that changes hits.status,
// a HIT's expiry, hits.failed_sentinel, participants.rejected or resume_secret, or inserts
// answers must tell this state in the same transaction.
// MEMORY  Items are kept for active HITs only; a completed or expired HIT keeps its progress
// (a retry of one of its answers is acknowledged with it). About 130 bytes per answer stored
// (the id index and the participant's list) and 100 per HIT.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "study_server/sqlite_database.h"

namespace percal::study_server {

class AnswerWriterState {
 public:
  enum class HitStatus { kActive, kCompleted, kExpired };
  struct Item {
    std::string stimulus_id;
    std::string gt_side;  // left | right
    bool sentinel = false;
  };
  struct Hit {
    int64_t participant_id = 0;
    HitStatus status = HitStatus::kActive;
    int64_t n_items = 0;
    int64_t answered = 0;  // answers stored: the next position
    int64_t expires_at_ms = 0;
    bool failed_sentinel = false;
    std::vector<Item> items;  // by position, while active
  };
  // One stored answer, in its participant's list (in the order stored, so by time).
  struct AnswerRef {
    int64_t row = 0;  // answers.id
    int64_t answered_at_ms = 0;
    const Hit* hit = nullptr;  // stable: hits are never erased (a Load rebuilds the lists too)
    bool burst_flagged = false;  // it has the burst_near_failed_sentinel flag
  };
  struct Participant {
    std::string resume_secret;  // empty: none stored (a participant from before schema 5: anything passes)
    bool rejected = false;
    int64_t sentinels = 0, sentinels_correct = 0;  // over all their HITs
    // (answered_at_ms, hit id) of each wrong sentinel answer (in a HIT marked failed_sentinel).
    std::vector<std::pair<int64_t, std::string>> failed_sentinels;
    std::vector<AnswerRef> answers;  // every stored answer of theirs, in the order stored
  };

  // Rebuilds everything from the tables; a HIT's expiry follows HitExpirySql (schema.h).
  void Load(Database& db, int64_t hit_timeout_ms);

  // Calls fn(hit_id, hit) for every HIT with status active (whether lapsed or not).
  template <typename Fn>
  void ForEachActiveHit(Fn&& fn) const {
    for (const auto& [id, hit] : hits_)
      if (hit.status == HitStatus::kActive) fn(id, hit);
  }

  // nullptr for an unknown HIT.
  Hit* FindHit(const std::string& hit_id);
  // A participant with no entry yet is one with no answers and not rejected.
  Participant& ParticipantOf(int64_t participant_id) { return participants_[participant_id]; }
  // The answer rows (answers.id) whose client_answer_id may be this one (the same hash), in the
  // order stored; empty: no stored answer has it. The caller compares the rows' ids.
  std::vector<int64_t> RowsMaybeWithId(const std::string& client_answer_id) const;
  // Whether the participant has a failed sentinel in a HIT other than `hit_id` answered at or
  // after `since_ms` (the burst rule's condition for a new answer).
  bool FailedSentinelSince(int64_t participant_id, const std::string& hit_id, int64_t since_ms) const;

  // The participant's resume secret was stored (a new participant, or one from before schema 5).
  void SecretStored(int64_t participant_id, const std::string& secret) { participants_[participant_id].resume_secret = secret; }
  void HitCreated(const std::string& hit_id, int64_t participant_id, int64_t expires_at_ms, std::vector<Item> items);
  void HitExpired(const std::string& hit_id);
  // An answer was stored as row `answer_row` at the HIT's next position at `answered_at_ms`
  // (with the burst flag or not): progress, expiry or completion, the answer's id, the
  // participant's list and the sentinel tallies.
  void Answered(Hit& hit, const std::string& client_answer_id, int64_t answer_row, int64_t answered_at_ms, bool burst_flagged, bool sentinel,
                bool chose_gt, int64_t expires_at_ms);
  // A wrong sentinel answer at `answered_at_ms` marked the HIT failed_sentinel.
  void SentinelFailed(Hit& hit, const std::string& hit_id, int64_t answered_at_ms);

  bool IsSentinel(const std::string& stimulus_id) const { return sentinels_.count(stimulus_id) > 0; }

 private:
  static uint64_t IdHash(const std::string& client_answer_id);
  // Load's pass over the answers (after the HITs): progress, expiry, lists and ids.
  void LoadAnswers(Database& db, int64_t hit_timeout_ms);

  std::unordered_set<std::string> sentinels_;  // sentinel stimulus ids
  std::unordered_map<std::string, Hit> hits_;
  std::unordered_map<int64_t, Participant> participants_;
  std::unordered_multimap<uint64_t, int64_t> answer_rows_;  // IdHash of every stored client_answer_id -> its row
};

}  // namespace percal::study_server
