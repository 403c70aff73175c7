// Group commit: request threads hand their answer (or HIT start) to one writer thread and
// block; the writer commits everything queued so far in one transaction and wakes each
// waiter with its own outcome, so the cost of an fsync is shared by all answers that
// arrived meanwhile.
// Pipelined sync: the writer's COMMIT writes the WAL frames without an fsync
// (CommitSync::kByCaller) and a sync thread makes them durable (WalSyncer, an fdatasync of the
// WAL). While group N syncs, the writer executes and commits group N+1; the next sync then
// covers every group committed before it began. While a sync runs, what arrives gathers and
// is committed just before the sync is expected to end, so a sync mostly acknowledges one
// large transaction rather than many small ones (the writer's CPU per transaction is shared);
// a sync that takes longer (a disk stall) gets another gathered group every expected sync
// time, so the writer never stops for it. When a sync ends while the writer is gathering or
// committing, the sync thread waits briefly for that group instead of starting without it.
// The writer begins at most one transaction per 4 ms, 8 ms while syncs take under 4 ms (a fast
// disk would otherwise give each answer a transaction, and its fixed cost, of its own). A group is acknowledged only after a sync
// that began after its COMMIT returned (and after its frames were handed to the kernel), so
// "committed and on disk before acknowledged" holds as with synchronous=FULL; a failed sync
// turns the group's replies into 503 (a retry finds its answer stored and is acknowledged
// after the next sync). Waking the waiters (a futex call each) is left to a third thread.
// A transaction takes every queued answer, however many (the group grows with the disk's
// fsync time, so a slow disk still carries the offered load), but at most max_starts HIT starts (each costs
// several answers' work): when hundreds of participants finish a HIT at once, their next
// HITs are spread over a few commits instead of holding up every answer behind them.
// (An answer never waits for a start queued before it: it carries a HIT id, so the start
// that made that HIT has already been committed.)
// CommitMode::kPerAnswer (the benchmark's baseline) commits each answer and each HIT start
// on its own, in the request's thread, with synchronous=FULL.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "study_server/study_store.h"
#include "study_server/wal_syncer.h"

namespace percal::study_server {

// A transaction that took long, for tracing a slow second to what the writer waited on.
struct SlowTransaction {
  std::chrono::steady_clock::time_point start;
  double ms = 0, lock_wait_ms = 0, commit_ms = 0;  // in all; for the store's lock; in COMMIT
  size_t writes = 0;
};

// What the writer has done so far (the benchmark prints it).
struct CommitterStats {
  int64_t transactions = 0;  // group mode: one COMMIT each
  int64_t syncs = 0;         // group mode: WAL syncs (each covers the transactions committed before it began)
  double sync_ms = 0;        // time in them
  int64_t writes = 0;        // answers and HIT starts in them
  double busy_ms = 0;        // time spent in StudyStore::CommitWrites
  double max_ms = 0;         // longest single transaction
  double cpu_ms = 0;         // CPU time of the writer thread in them (busy - cpu: waiting for disk or CPU)
  CommitCosts costs;         // answers, HIT starts, CPU in the starts, time in COMMIT
  std::vector<int64_t> group_sizes;  // [n] = transactions of n writes
  std::vector<int64_t> sync_sizes;   // [n] = syncs that acknowledged n writes
  std::vector<double> commit_ms;     // COMMIT wall time of each transaction
  std::vector<SlowTransaction> slow_transactions;  // over 5 ms, the first 100,000
};

class AnswerCommitter {
 public:
  AnswerCommitter(StudyStore& store, CommitMode mode, size_t max_starts = 64);
  ~AnswerCommitter();
  AnswerCommitter(const AnswerCommitter&) = delete;
  AnswerCommitter& operator=(const AnswerCommitter&) = delete;

  // Blocks until the answer is durably committed (or refused).
  AnswerOutcome Submit(const AnswerRequest& answer);
  // Blocks until the participant's HIT is created (durably) or resumed; the body is
  // StudyStore::StartOrResume's reply when the status is 200.
  AnswerOutcome Start(const ParticipantInfo& who);
  CommitterStats stats();

 private:
  struct Pending {
    StoreWrite write;
    std::promise<AnswerOutcome> done;
  };
  struct Committed {
    std::vector<Pending*> batch;
    std::vector<AnswerOutcome> outcomes;
  };
  AnswerOutcome Enqueue(StoreWrite write, std::deque<Pending*>& queue);
  void WriterLoop();
  void SyncerLoop();
  void NotifierLoop();
  static AnswerOutcome StorageFailure(const std::exception& e);

  StudyStore& store_;
  CommitMode mode_;
  size_t max_starts_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Pending*> answers_, starts_;
  bool stop_ = false;
  CommitterStats stats_;  // guarded by mu_
  std::unique_ptr<WalSyncer> syncer_;
  std::mutex unsynced_mu_;
  std::condition_variable sync_cv_;      // the sync thread waits on it for a committed group
  std::condition_variable unsynced_cv_;  // the writer waits on it for the sync thread to take one
  std::deque<Committed> unsynced_;  // committed, waiting for a sync; guarded by unsynced_mu_
  bool writer_done_ = false;        // guarded by unsynced_mu_
  // When the running sync began and moving averages of a sync's and a transaction's time
  // (ms), to commit the next group just before the sync ends; guarded by unsynced_mu_.
  std::chrono::steady_clock::time_point sync_started_;
  std::chrono::steady_clock::time_point gathered_during_;  // the sync the writer committed a gathered group during
  std::chrono::steady_clock::time_point last_gathered_;    // when it last did
  double sync_ms_estimate_ = 0, commit_ms_estimate_ = 0;
  // The writer is waiting to commit a gathered group / committing one; the sync thread asks
  // for that group before it starts (all guarded by unsynced_mu_).
  bool writer_gathering_ = false, writer_committing_ = false, sync_wants_group_ = false;
  std::chrono::steady_clock::time_point last_commit_;  // when the writer's last transaction began (writer thread only)
  std::mutex committed_mu_;
  std::condition_variable committed_cv_;
  std::deque<Committed> committed_;  // synced, to be handed over; guarded by committed_mu_
  bool syncer_done_ = false;         // guarded by committed_mu_
  std::thread writer_, syncer_thread_, notifier_;
};

}  // namespace percal::study_server
