// The study's state in SQLite: stimuli, participants, HITs (with their assigned pairs and
// server-side left/right), answers and flags. One connection, one writer: every public call
// takes the store's mutex and runs in its own BEGIN IMMEDIATE transaction, so concurrent
// participants never see or make inconsistent counts.
//
// ASSIGNMENT  A new HIT takes the trial stimuli with the fewest (valid answers + unanswered
//             items of active, unexpired HITs), below the target, never one the participant
//             has had before; ties are broken by the seeded RNG. Sentinels go to random
//             positions; the ground-truth side of each pair is random and stored. The counts
//             are kept in memory (AssignmentIndex), changed in the transactions that change
//             them and reloaded from the database when one of those does not commit.
// FILES       study_store.cc (opening, transactions, stimuli), study_store_assignment.cc,
//             study_store_answers.cc (answers and checks), study_store_admin.cc (read-only queries).
// ANSWERS     CommitWrites() validates and applies a batch of answers and HIT starts in one
//             transaction (group commit) and returns only after COMMIT, i.e. after fsync
//             (WAL + synchronous=FULL), unless the caller syncs the WAL itself
//             (CommitSync::kByCaller: the group committer's pipelined sync).
//             client_answer_id is unique (held by the in-memory id index, AnswerWriterState;
//             schema 8 has no database index on it): a retry returns the original acknowledgement.
//             Answers must come in position order, to the caller's own active HIT.
//             What an answer's checks read (HIT progress, items, the participant's resume
//             secret and state, the stored ids) is in memory (AnswerWriterState), so an answer costs its writes:
//             the answer row and its flags (the HIT's row only when the answer completes it).
//             File databases: the pipelined group commits (kByCaller) run on a second
//             connection at synchronous=NORMAL without SQLite's foreign-key checks (the writer
//             checks every key against its in-memory state); everything else on the first.
// IDENTITY    A participant's first session stores its resume secret (the client's, else a
//             random one) and every session reply returns it; a later session, an answer or
//             feedback for that participant without it is refused (409 for a session, 403
//             otherwise) before anything is written or shown.
// RESERVATION A new HIT holds its items for hit.reservation_minutes; its first answer
//             extends it to hit.hit_timeout_minutes after each answer. The row keeps the
//             reservation's expiry; the last answer's time decides after it (HitExpirySql).
// CHECKS      too_fast (the server's response time, else the client's, below
//             checks.min_response_ms); failed_sentinel (a wrong sentinel flags every
//             answer of its HIT); burst_near_failed_sentinel (the participant's answers
//             within checks.burst_window_seconds of a failed sentinel);
//             a participant whose sentinel accuracy over all HITs falls below the threshold
//             is rejected. Nothing is deleted; reasons are rows of answer_flags.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <variant>
#include <vector>

#include "study_server/answer_writer_state.h"
#include "study_server/assignment_index.h"
#include "study_server/sqlite_database.h"
#include "study_server/served_stimulus_set.h"
#include "study_server/study_config.h"
#include "study_server/wal_checkpointer.h"

namespace percal::study_server {

// An error to report to the client as an HTTP status with a readable message.
struct ApiError : std::runtime_error {
  ApiError(int status, const std::string& what) : std::runtime_error(what), status(status) {}
  int status;
};

struct ParticipantInfo {
  std::string recruitment;  // mturk | prolific | lab
  std::string secret;       // resume secret (the page makes one; empty: the store makes one for a new participant)
  bool may_create = true;   // false: refuse to create a new participant (per-address limit reached)
  std::string external_id;  // workerId, PROLIFIC_PID or the lab code
  std::string assignment_id, mturk_hit_id, turk_submit_to;  // MTurk
  std::string study_id, session_id;                          // Prolific
  std::string user_agent;   // valid UTF-8, at most 300 bytes (the HTTP layer cuts it)
};

struct AnswerRequest {
  std::string client_answer_id;
  std::string hit_id;
  int position = -1;
  std::string stimulus_id;
  std::string chosen_side;  // left | right
  double response_ms = 0;         // as the client measured it
  std::string secret;             // the participant's resume secret
  double server_response_ms = std::numeric_limits<double>::quiet_NaN();  // measured by the server (ResponseClock); NaN: unknown
};

// A stored answer's acknowledgement, as the writer knows it; its JSON (AckBody) is built by
// the request's own thread, off the writer.
struct AnswerAck {
  int64_t answer_id = 0;
  bool duplicate = false;
  int64_t answered = 0, total = 0;
  nlohmann::json completion;  // set when the answer finished the HIT (rare: read in the writer)
};

// The outcome of one write: an HTTP status and the JSON body to send. A group commit's
// accepted answer may carry `ack` instead of a body (CommitWrites with AckBodies::kDeferred).
struct AnswerOutcome {
  int status = 200;
  nlohmann::json body;
  std::optional<AnswerAck> ack = std::nullopt;
};

// The reply to `a` acknowledged as `ack`.
nlohmann::json AckBody(const AnswerRequest& a, const AnswerAck& ack);

// One write of a group commit: an answer, or a participant starting or resuming a HIT.
using StoreWrite = std::variant<AnswerRequest, ParticipantInfo>;

// Where a group commit's time went (the benchmark prints it); filled when asked for.
struct CommitCosts {
  int64_t answers = 0, starts = 0;
  double start_cpu_ms = 0;  // writer thread CPU inside HIT starts
  double commit_ms = 0;     // wall time of the COMMIT (WAL write and fsync)
  double commit_cpu_ms = 0; // writer thread CPU inside the COMMIT (writing the WAL frames)
  double lock_wait_ms = 0;  // waiting for the store's lock (a WAL restart's checkpoint holds it)
};

enum class CommitSync { kAtCommit, kByCaller };
enum class AckBodies { kBuilt, kDeferred };  // kDeferred: accepted answers carry AnswerOutcome::ack, no body

int64_t SystemNowMs();
double ThreadCpuMs();  // CPU time of the calling thread
std::string IsoUtc(int64_t ms);

class StudyStore {
 public:
  StudyStore(const std::string& db_path, StudyConfig config, std::function<int64_t()> now_ms = SystemNowMs);

  // Inserts the set's stimuli; throws std::invalid_argument if a stored stimulus differs, if
  // the database holds stimuli the set lacks, or if the database already holds stimuli and
  // the set adds new ones (unless `allow_added`).
  void ImportStimuli(const StimulusSet& set, bool allow_added = false);

  // Creates or resumes the participant's HIT. Returns {"status": "active", "hit": ...},
  // "already_done", "targets_met" or "rejected" (with "completion" where one applies).
  nlohmann::json StartOrResume(const ParticipantInfo& who);
  std::vector<AnswerOutcome> CommitAnswers(const std::vector<AnswerRequest>& batch);
  // Answers and HIT starts in one transaction, each with its own outcome (a refused answer
  // does not stop the others); throws only if the transaction itself fails.
  // kByCaller: the COMMIT writes the WAL frames without an fsync (synchronous=NORMAL for this
  // transaction only); the caller syncs the WAL (WalSyncer) before it acknowledges anything.
  std::vector<AnswerOutcome> CommitWrites(const std::vector<StoreWrite>& batch, CommitCosts* costs = nullptr,
                                          CommitSync sync = CommitSync::kAtCommit, AckBodies bodies = AckBodies::kBuilt);
  // The WAL file's name as SQLite's VFS takes it (for WalSyncer); nullptr for an in-memory database.
  const char* WalFileName();
  // What the WAL checkpointer has done (file databases; zeros otherwise).
  CheckpointerStats checkpointer_stats();

  void SaveFeedback(const std::string& hit_id, const std::string& secret, const std::string& text);

  // Relative image path of the pair at (hit, position) for side left|right; throws ApiError.
  std::string ImageForItem(const std::string& hit_id, int position, const std::string& side);
  // Relative image path of a stimulus' gt|perturbed image; throws ApiError.
  std::string ImageForStimulus(const std::string& stimulus_id, const std::string& which);

  nlohmann::json AdminSummary();
  nlohmann::json StimuliForGallery();
  // Runs `fn` with the connection under the store's lock (export, tests).
  void WithDatabase(const std::function<void(Database&)>& fn);

  // Per trial stimulus: valid answers + unanswered items of unexpired active HITs, as the
  // in-memory index has them (tests compare it with the database).
  std::map<std::string, int64_t> AssignmentCounts();

  const StudyConfig& config() const { return config_; }
  int64_t HitTimeoutMs() const { return int64_t{config_.hit_timeout_minutes} * 60000; }

 private:
  // The prepared statement for this SQL text on the running transaction's connection
  // (prepared once per connection, cached by its text).
  Statement& Stmt(std::string_view sql);
  // Rebuilds the in-memory state (assignment counts, writer state) if a transaction did not commit.
  void LoadMemoryIfStale();
  // Runs `fn` in one transaction; if it does not commit, the in-memory state is reloaded from
  // the database before the next use. An ApiError is a refusal made before any write, so it
  // rolls back without a reload.
  void InTransaction(const std::function<void()>& fn);
  nlohmann::json StartOrResumeLocked(const ParticipantInfo& who, int64_t now);
  nlohmann::json HitJson(const std::string& hit_id);
  nlohmann::json HitJson(const std::string& hit_id, const std::vector<std::string>& items, int answered);
  nlohmann::json CompletionJson(const std::string& hit_id);
  // One answer of a group commit: validated from memory, then written (study_store_answers.cc).
  AnswerOutcome CommitOne(const AnswerRequest& a, int64_t now);
  // The HIT, once `secret` is the resume secret of its participant (from memory); throws
  // ApiError 404 for an unknown HIT, 403 for a wrong secret. Participants stored before
  // schema 5 have none: anything passes.
  AnswerWriterState::Hit& HitWithSecret(const std::string& hit_id, const std::string& secret);
  // The stored answer's acknowledgement for a retry of it; nullopt if no answer has this id
  // (the id's hash collided); throws ApiError 409 if the id was used for another answer.
  std::optional<AnswerOutcome> RetryAck(const AnswerRequest& a, const AnswerWriterState::Hit& hit);
  // Throws ApiError unless the answer is the HIT's next one, for its assigned pair, in time.
  void CheckAnswerFits(const AnswerRequest& a, const AnswerWriterState::Hit& hit, int64_t now);
  // The answer's own flags (too_fast, failed_sentinel, burst_near_failed_sentinel): their count.
  int OwnFlags(const AnswerRequest& a, const AnswerWriterState::Hit& hit, int64_t now, const char* (&flags)[3]);
  // Inserts the answer row and marks its item answered; returns the answer's id.
  int64_t InsertAnswer(const AnswerRequest& a, int64_t participant_id, bool chose_gt, bool valid, int64_t now);
  AnswerOutcome Acknowledge(const AnswerRequest& a, int64_t answer_id, bool duplicate, const AnswerWriterState::Hit& hit);
  // Adds the flag to the answer row unless it has it; a new flag invalidates a valid answer.
  void FlagRow(int64_t row, const char* reason, int64_t now);
  // Sets valid = 0 on the answer if it is valid, keeping the assignment index in step.
  void InvalidateRow(int64_t row);
  // A wrong sentinel answer (just stored, in `hit` of participant `p`): marks the HIT and flags
  // its answers and those of the burst window, found in the writer's state.
  void ApplySentinelFailure(AnswerWriterState::Hit& hit, const std::string& hit_id, AnswerWriterState::Participant& p, int64_t now);
  void UpdateRejection(int64_t participant_id, AnswerWriterState::Participant& p, int64_t now);
  // answered_at text of `now`, formatted once per group commit.
  const std::string& AnsweredAt(int64_t now);
  // Returns the new HIT's id and its stimuli by position in `items`; "" when targets are met.
  std::string CreateHit(int64_t participant_id, int64_t now, std::vector<std::string>& items);
  std::string RandomToken(int hex_chars);

  StudyConfig config_;
  std::function<int64_t()> now_ms_;
  std::mutex mu_;
  Database db_;  // reads and every write at synchronous=FULL with foreign keys checked
  // File databases: the pipelined group commits' own connection, kept at synchronous=NORMAL
  // (the caller syncs the WAL) and without SQLite's foreign-key checks (the writer checks
  // every key it writes against its in-memory state). Switching one connection between the
  // two would re-prepare every cached statement: PRAGMA foreign_keys expires them.
  std::unique_ptr<Database> pipelined_db_;
  // File databases: the admin dashboard's reads, outside mu_ (query_only), one at a time.
  std::unique_ptr<Database> admin_db_;
  std::mutex admin_mu_;
  Database* writing_ = &db_;  // the connection of the running transaction (Stmt, InTransaction)
  AssignmentIndex assignment_;
  AnswerWriterState writer_state_;
  bool memory_stale_ = true;  // reload both before use (start-up, or a transaction rolled back)
  struct CachedStatement {
    CachedStatement(const Database& db, std::string_view text) : sql(text), statement(db, sql) {}
    std::string sql;
    Statement statement;
  };
  using StatementCache = std::unordered_map<std::string_view, std::unique_ptr<CachedStatement>>;  // keys view their own sql
  StatementCache statements_, pipelined_statements_;  // of db_, of pipelined_db_
  std::pair<int64_t, std::string> answered_at_{-1, ""};
  std::mt19937_64 rng_;       // study randomization: seeded, reproducible
  std::random_device secure_; // HIT ids and completion codes: unguessable
  std::unique_ptr<WalCheckpointer> checkpointer_;  // file databases: checkpoints off the commit path
};

}  // namespace percal::study_server
