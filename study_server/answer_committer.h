// Group commit: request threads hand their answer (or HIT start) to one writer thread and
// block; the writer commits everything queued so far in one transaction (one fsync) and
// wakes each waiter with its own outcome. While it waits on the disk the next batch gathers, so the
// cost of an fsync is shared by all answers that arrived meanwhile. No answer is
// acknowledged before the COMMIT holding it has returned. Waking the waiters (a futex call
// each) is left to a second thread, so the writer goes straight on to the next transaction.
// A transaction takes every queued answer, however many (the group grows with the disk's
// fsync time, so a slow disk still carries the offered load), but at most max_starts HIT starts (each costs
// several answers' work): when hundreds of participants finish a HIT at once, their next
// HITs are spread over a few commits instead of holding up every answer behind them.
// (An answer never waits for a start queued before it: it carries a HIT id, so the start
// that made that HIT has already been committed.)
// CommitMode::kPerAnswer (the benchmark's baseline) commits each answer and each HIT start
// on its own, in the request's thread.
#pragma once

#include <condition_variable>
#include <deque>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "study_server/study_store.h"

namespace percal::study_server {

// What the writer has done so far (the benchmark prints it).
struct CommitterStats {
  int64_t transactions = 0;  // group mode: one COMMIT (one WAL fsync) each
  int64_t writes = 0;        // answers and HIT starts in them
  double busy_ms = 0;        // time spent in StudyStore::CommitWrites
  double max_ms = 0;         // longest single transaction
  double cpu_ms = 0;         // CPU time of the writer thread in them (busy - cpu: waiting for disk or CPU)
  CommitCosts costs;         // answers, HIT starts, CPU in the starts, time in COMMIT
  std::vector<int64_t> group_sizes;  // [n] = transactions of n writes
  std::vector<double> commit_ms;     // COMMIT wall time of each transaction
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
  std::mutex committed_mu_;
  std::condition_variable committed_cv_;
  std::deque<Committed> committed_;  // guarded by committed_mu_
  bool writer_done_ = false;         // guarded by committed_mu_
  std::thread writer_, notifier_;
};

}  // namespace percal::study_server
