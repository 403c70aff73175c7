#include "study_server/answer_committer.h"

#include "study_server/wal_write_coalescing_vfs.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <ctime>
#include <vector>

namespace percal::study_server {

namespace {

// A group commit has a fixed cost in the writer (BEGIN, COMMIT, the WAL write's locks, waking
// the sync thread). With a fast disk the sync ends before the next answer arrives, so without
// a pause every answer got a transaction of its own: 1.5 answers per transaction and 68-73 us
// of writer CPU per answer at 2,500 answers/s. 4 ms between transactions gives groups of about
// 9 answers there and 29-34 us (2 ms: 5 answers, 34-39 us; 5 ms: 11.5 answers, 32 us, the rest
// is per answer). An answer waits at most that long for its transaction to begin, and one that
// arrives after a quiet moment does not wait.
constexpr auto kMinCommitInterval = std::chrono::milliseconds(4);
// With a fast disk (syncs shorter than kFastSyncMs), 8 ms: since schema 8 an answer costs less,
// so the fixed cost is a larger share. 18 answers per transaction and 24.6-24.8 us per answer
// against 9.3 answers and 28.9-31.6 us at 4 ms, with p99 17-18 ms instead of 12-14 ms
// (bench_server at the real fsync, 2026-12-22). With a 15 ms sync, 8 ms gave the same CPU
// (23-24 us, the groups are already large there) and p99 44-45 ms against 41 ms: slow disks keep 4 ms.
constexpr auto kFastDiskCommitInterval = std::chrono::milliseconds(8);
constexpr double kFastSyncMs = 4;

}  // namespace

AnswerCommitter::AnswerCommitter(StudyStore& store, CommitMode mode, size_t max_starts)
    : store_(store), mode_(mode), max_starts_(max_starts) {
  if (mode_ == CommitMode::kGroup) {
    syncer_ = std::make_unique<WalSyncer>(store_.WalFileName());
    notifier_ = std::thread([this] { NotifierLoop(); });
    syncer_thread_ = std::thread([this] { SyncerLoop(); });
    writer_ = std::thread([this] { WriterLoop(); });
  }
}

AnswerCommitter::~AnswerCommitter() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
  {
    std::lock_guard lock(unsynced_mu_);
    writer_done_ = true;
  }
  sync_cv_.notify_all();
  if (syncer_thread_.joinable()) syncer_thread_.join();  // after every committed group is synced
  {
    std::lock_guard lock(committed_mu_);
    syncer_done_ = true;
  }
  committed_cv_.notify_all();
  if (notifier_.joinable()) notifier_.join();  // after every synced outcome is handed over
}

void AnswerCommitter::NotifierLoop() {
  pthread_setname_np(pthread_self(), "percal-notifier");
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), -10);  // as the writer (see there); acks wait for it too
  for (;;) {
    std::deque<Committed> ready;
    {
      std::unique_lock lock(committed_mu_);
      committed_cv_.wait(lock, [&] { return syncer_done_ || !committed_.empty(); });
      if (committed_.empty()) return;
      ready.swap(committed_);
    }
    for (auto& c : ready)
      for (size_t i = 0; i < c.batch.size(); ++i) c.batch[i]->done.set_value(std::move(c.outcomes[i]));
  }
}

void AnswerCommitter::SyncerLoop() {
  pthread_setname_np(pthread_self(), "percal-syncer");
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), -10);  // as the writer: every ack waits for it
  for (;;) {
    std::deque<Committed> groups;
    {
      std::unique_lock lock(unsynced_mu_);
      sync_cv_.wait(lock, [&] { return writer_done_ || !unsynced_.empty(); });
      if (unsynced_.empty()) return;
      // The writer is gathering for this sync or committing a group: the answers it holds would
      // otherwise wait for the sync after this one. Ask for its group and wait for it, briefly.
      if (writer_gathering_ || writer_committing_) {
        sync_wants_group_ = true;
        unsynced_cv_.notify_all();
        const auto grace = std::chrono::duration<double, std::milli>(std::min(1.0 + 3 * commit_ms_estimate_, 5.0));
        sync_cv_.wait_for(lock, grace, [&] { return writer_done_ || (!writer_gathering_ && !writer_committing_); });
        sync_wants_group_ = false;
      }
      groups.swap(unsynced_);  // all committed (and written) before this sync begins
      sync_started_ = std::chrono::steady_clock::now();
    }
    unsynced_cv_.notify_all();  // the writer may commit the next group
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = syncer_->Sync();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    {
      std::lock_guard lock(unsynced_mu_);
      sync_ms_estimate_ += 0.2 * (ms - sync_ms_estimate_);
    }
    size_t writes = 0;
    for (auto& c : groups) {
      writes += c.batch.size();
      if (rc == SQLITE_OK) continue;
      for (auto& outcome : c.outcomes)
        if (outcome.status == 200)
          outcome = {503, {{"ok", false}, {"error", "the answer could not be confirmed on disk (WAL sync failed, SQLite error " +
                                                        std::to_string(rc) + "); retry"}}};
    }
    {
      std::lock_guard lock(committed_mu_);
      for (auto& c : groups) committed_.push_back(std::move(c));
    }
    committed_cv_.notify_one();
    std::lock_guard lock(mu_);
    stats_.syncs++, stats_.sync_ms += ms;
    if (stats_.sync_sizes.size() <= writes) stats_.sync_sizes.resize(writes + 1);
    ++stats_.sync_sizes[writes];
  }
}

AnswerOutcome AnswerCommitter::StorageFailure(const std::exception& e) {
  return {503, {{"ok", false}, {"error", std::string("the answer was not saved (storage error: ") + e.what() + "); retry"}}};
}

AnswerOutcome AnswerCommitter::Submit(const AnswerRequest& answer) {
  if (mode_ == CommitMode::kGroup) {
    AnswerOutcome outcome = Enqueue(answer, answers_);
    if (outcome.ack) outcome.body = AckBody(answer, *outcome.ack), outcome.ack.reset();  // in this request's thread, not the writer's
    return outcome;
  }
  try {
    return store_.CommitAnswers({answer}).at(0);
  } catch (const std::exception& e) {
    return StorageFailure(e);
  }
}

AnswerOutcome AnswerCommitter::Start(const ParticipantInfo& who) {
  if (mode_ == CommitMode::kGroup) return Enqueue(who, starts_);
  try {
    return {200, store_.StartOrResume(who)};
  } catch (const ApiError& e) {  // refused (e.g. a session without its secret), nothing written
    return {e.status, {{"ok", false}, {"error", e.what()}}};
  } catch (const std::exception& e) {
    return StorageFailure(e);
  }
}

CommitterStats AnswerCommitter::stats() {
  std::lock_guard lock(mu_);
  return stats_;
}

AnswerOutcome AnswerCommitter::Enqueue(StoreWrite write, std::deque<Pending*>& queue) {
  Pending p{std::move(write), {}};
  auto result = p.done.get_future();
  {
    std::lock_guard lock(mu_);
    if (stop_) return {503, {{"ok", false}, {"error", "the server is shutting down; retry"}}};
    queue.push_back(&p);
  }
  cv_.notify_one();
  return result.get();
}

void AnswerCommitter::WriterLoop() {
  pthread_setname_np(pthread_self(), "percal-writer");  // found by name in perf and top
  // Every request waits for this one thread; on a busy machine with hundreds of request
  // threads it must not wait for its time slice. Raising its priority needs CAP_SYS_NICE;
  // without it the writer runs at the normal priority.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), -10) != 0)
    std::fprintf(stderr, "percal: the answer writer runs at normal priority (setpriority: %s)\n", std::strerror(errno));
  std::vector<StoreWrite> writes;
  for (;;) {
    {
      // A committed group waiting means a sync is running: what arrives meanwhile gathers and
      // is committed just before that sync is expected to end (or when it ends, if sooner), so
      // one transaction, not many, is ready for the next sync (the writer's CPU per
      // transaction is shared by more answers) and no answer misses the next sync for it.
      // A sync that runs longer (a disk stall of 100 ms or more) does not stop the writer:
      // it commits again every expected sync time, so when the stall ends everything that
      // arrived during it is committed and the next sync covers it at once.
      std::unique_lock lock(unsynced_mu_);
      if (!unsynced_.empty()) {
        const auto ms = [](double v) {
          return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double, std::milli>(v));
        };
        const auto lead = 0.5 + 2 * commit_ms_estimate_;
        const auto due = sync_started_ == gathered_during_ ? last_gathered_ + ms(std::max(sync_ms_estimate_, 1.0))
                                                           : sync_started_ + ms(sync_ms_estimate_ - lead);
        writer_gathering_ = true;
        if (!unsynced_cv_.wait_until(lock, due, [&] { return unsynced_.empty() || sync_wants_group_; }))
          gathered_during_ = sync_started_, last_gathered_ = std::chrono::steady_clock::now();
        // Gathering ends as committing begins (if there is anything to commit), with no moment
        // between them in which the sync thread could start without this group.
        std::lock_guard queue(mu_);
        writer_committing_ = !answers_.empty() || !starts_.empty();
        writer_gathering_ = false;
        if (!writer_committing_) sync_cv_.notify_one();  // nothing to add: the sync need not wait
      }
    }
    // At most one transaction per interval: with a fast disk the sync ends before the next
    // answer arrives, and each answer would pay a transaction's fixed cost alone.
    bool fast_disk = false;
    {
      std::lock_guard lock(unsynced_mu_);
      fast_disk = sync_ms_estimate_ < kFastSyncMs;
    }
    std::this_thread::sleep_until(last_commit_ + (fast_disk ? kFastDiskCommitInterval : kMinCommitInterval));
    std::vector<Pending*> batch;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !answers_.empty() || !starts_.empty(); });
      if (answers_.empty() && starts_.empty()) return;  // stopping, nothing left (writer_committing_ is false then)
      batch.assign(answers_.begin(), answers_.end());  // everything pending
      answers_.clear();
      for (size_t n = 0; n < max_starts_ && !starts_.empty(); ++n) batch.push_back(starts_.front()), starts_.pop_front();
    }
    writes.clear();  // kept across groups: its buffer (several KiB) is not allocated for each
    for (auto* p : batch) writes.push_back(std::move(p->write));
    const auto t0 = std::chrono::steady_clock::now();
    last_commit_ = t0;
    const double cpu0 = ThreadCpuMs();
    CommitCosts costs;
    Committed committed;
    try {
      committed.outcomes = store_.CommitWrites(writes, &costs, CommitSync::kByCaller, AckBodies::kDeferred);
      // The frames go to the kernel before the sync thread can see this group, so its
      // fdatasync covers them.
      if (const int rc = FlushWalWritesOfThisThread(); rc != SQLITE_OK)
        throw std::runtime_error("writing the WAL failed (SQLite error " + std::to_string(rc) + ")");
    } catch (const std::exception& e) {
      committed.outcomes.assign(batch.size(), StorageFailure(e));
    }
    const size_t n = batch.size();
    committed.batch = std::move(batch);
    const double commit_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    {
      std::lock_guard lock(unsynced_mu_);
      unsynced_.push_back(std::move(committed));
      writer_committing_ = false;
      commit_ms_estimate_ += 0.2 * (commit_ms - commit_ms_estimate_);
    }
    sync_cv_.notify_one();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mu_);
    stats_.transactions++, stats_.writes += static_cast<int64_t>(n), stats_.busy_ms += ms;
    stats_.max_ms = std::max(stats_.max_ms, ms);
    stats_.cpu_ms += ThreadCpuMs() - cpu0;
    stats_.costs.answers += costs.answers, stats_.costs.starts += costs.starts;
    stats_.costs.start_cpu_ms += costs.start_cpu_ms, stats_.costs.commit_ms += costs.commit_ms;
    stats_.costs.commit_cpu_ms += costs.commit_cpu_ms, stats_.costs.lock_wait_ms += costs.lock_wait_ms;
    if (stats_.group_sizes.size() <= n) stats_.group_sizes.resize(n + 1);
    ++stats_.group_sizes[n];
    if (stats_.commit_ms.size() < 100000) stats_.commit_ms.push_back(costs.commit_ms);
    if (ms > 5 && stats_.slow_transactions.size() < 100000) stats_.slow_transactions.push_back({t0, ms, costs.lock_wait_ms, costs.commit_ms, n});
  }
}

}  // namespace percal::study_server
