#include "study_server/answer_committer.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

namespace percal::study_server {

namespace {
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}
}  // namespace

AnswerCommitter::AnswerCommitter(StudyStore& store, CommitMode mode, size_t max_batch, size_t max_starts)
    : store_(store), mode_(mode), max_batch_(max_batch), max_starts_(max_starts) {
  if (mode_ == CommitMode::kGroup) writer_ = std::thread([this] { WriterLoop(); });
}

AnswerCommitter::~AnswerCommitter() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
}

AnswerOutcome AnswerCommitter::StorageFailure(const std::exception& e) {
  return {503, {{"ok", false}, {"error", std::string("the answer was not saved (storage error: ") + e.what() + "); retry"}}};
}

AnswerOutcome AnswerCommitter::Submit(const AnswerRequest& answer) {
  if (mode_ == CommitMode::kGroup) return Enqueue(answer, answers_);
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
  for (;;) {
    std::vector<Pending*> batch;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !answers_.empty() || !starts_.empty(); });
      if (answers_.empty() && starts_.empty()) return;  // stopping, nothing left
      while (!answers_.empty() && batch.size() < max_batch_) batch.push_back(answers_.front()), answers_.pop_front();
      for (size_t n = 0; n < max_starts_ && !starts_.empty(); ++n) batch.push_back(starts_.front()), starts_.pop_front();
    }
    std::vector<StoreWrite> writes;
    writes.reserve(batch.size());
    for (auto* p : batch) writes.push_back(std::move(p->write));
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = ThreadCpuMs();
    try {
      auto outcomes = store_.CommitWrites(writes);
      for (size_t i = 0; i < batch.size(); ++i) batch[i]->done.set_value(std::move(outcomes[i]));
    } catch (const std::exception& e) {
      for (auto* p : batch) p->done.set_value(StorageFailure(e));
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mu_);
    stats_.transactions++, stats_.writes += static_cast<int64_t>(batch.size()), stats_.busy_ms += ms;
    stats_.max_ms = std::max(stats_.max_ms, ms);
    stats_.cpu_ms += ThreadCpuMs() - cpu0;
  }
}

}  // namespace percal::study_server
