// bench_server: 500 concurrent participants answering over loopback against the study
// server, measuring acknowledged (durable) answers per second, latency, and lost or
// duplicated answers. Two modes in the same run on fresh databases:
//   per_answer  baseline: one transaction (one WAL fsync, synchronous=FULL) per answer
//   group       the server's design: answers queued while a commit runs share the next one
// Participants are paced (open loop): each sends one answer every `participants / rate`
// seconds on average, so latency is measured at the offered rate, not at saturation, and from
// the intended send time (an answer that goes out late counts the delay).
// Arrivals (--arrivals):
//   staggered  (default) participants arrive at random over one HIT's duration before the
//              window and each answer's interval is drawn from U[0.5, 1.5] x the period:
//              the window sees a steady state with HITs ending at random times (about 125
//              new HITs per second at 500 participants), as people who answer at their own pace do.
//   lockstep   every participant arrives within one period and answers exactly every period,
//              so all 500 need their next HIT within the same 200 ms every 20 answers: a stress
//              case that real participants do not produce.
// usage: bench_server [--participants 500] [--rate 2500] [--seconds 8] [--threads 600] [--warm-sessions 0|1]
//                     [--arrivals staggered|lockstep] [--modes per_answer,group]   (the ratio columns need the baseline first)
//                     [--fsync-ms 0] [--attention-flags on|off]
// --attention-flags off: no failed_sentinel or burst flags (the simulated participants pick
// sides alternately, so with them on 96 % of the answers get flagged); the honest-participant
// case, where the writer writes the answer row alone.
// --fsync-ms X emulates a slower disk: every sync SQLite makes takes at least X ms (a sleep
// after the real one, in a VFS over the default; see sync_timing_vfs.h). At X >= 5 the
// per-answer baseline cannot keep up at all: run --modes group.
// Yardstick: before the modes, an fsync probe (4 KiB write + fdatasync, 200 times, on the
// benchmark's folder) tells a slow disk from a slow change; each mode also prints the WAL
// syncs its commits made and those of the checkpointer's thread (timed in the VFS), the
// writer's CPU per answer and per HIT start,
// and the distribution of group sizes.
// Each mode also prints the WAL's size after it and the checkpointer's log restarts (the
// times it held the writer), and a trace of its tail: every sync (thread, file, time), every
// checkpoint, every transaction over 5 ms with its wait for the store's lock, the kernel's
// dirty and writeback pages and all processes' disk writes every 20 ms; for the slowest syncs,
// the restarts' seconds and each second whose p99 is 50 ms or more, what happened around it. On a machine shared between sessions, run it in a session of its
// own with a raised autogroup, e.g. setsid sh -c 'echo -20 > /proc/self/autogroup; exec
// bench_server ...': with sched_autogroup, other sessions' jobs at nice 19 still take their
// session's share of the CPU (the "scheduling:" line says how a run was scheduled).
// --warm-sessions 1 creates every participant's first HIT before the timed window (the
// answer path alone); 0 (default) lets HIT creation compete with answers inside it.
#include <fcntl.h>
#include <httplib.h>
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "study_server/study_server.h"
#include "sync_timing_vfs.h"
#include "synthetic_set.h"

using namespace percal::study_server;
using Clock = std::chrono::steady_clock;

namespace {

// The kernel's dirty and writeback page cache (/proc/meminfo) and the sectors written to all
// disks (/proc/diskstats): writeback of other files, or of other processes, that a WAL sync may
// wait behind.
struct KernelSample {
  Clock::time_point at;
  int64_t dirty_kb = 0, writeback_kb = 0, sectors_written = 0;
};

struct Result {
  std::string mode;
  double answers_per_s = 0;
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
  double session_ms = 0;  // mean latency of creating or resuming a HIT
  int64_t acked = 0, lost = 0, duplicated = 0, unacknowledged_rows = 0, retries = 0, hits = 0;
  std::vector<double> p99_by_second;  // by intended send time: where the tail comes from
  CommitterStats commits;  // group mode only
  double cpu_s = 0;        // process CPU (server and load generator) during the mode
  std::vector<double> wal_sync_ms;  // every WAL sync of the mode's commits, as timed in the VFS
  std::vector<double> checkpoint_sync_ms;  // the WAL syncs of the checkpointer's thread (off the commit path)
  CheckpointerStats checkpointer;
  int64_t wal_bytes = 0, db_bytes = 0;  // file sizes after the mode: the WAL must stay bounded
  Clock::time_point start;                  // the window's start
  std::vector<percal::bench::SyncEvent> syncs;  // every WAL and database sync
  int64_t wal_bytes_written = 0, db_bytes_written = 0;
  std::vector<KernelSample> kernel;  // dirty pages and disk writes, every 20 ms
};


// q-quantile of sorted values (0 when empty).
double Quantile(const std::vector<double>& sorted, double q) {
  return sorted.empty() ? 0.0 : sorted[static_cast<size_t>(q * static_cast<double>(sorted.size() - 1))];
}

// The yardstick: `n` times a 4 KiB write at the end of a file and fdatasync, as a WAL commit
// does; sorted durations in ms.
std::vector<double> FsyncProbe(const std::filesystem::path& dir, int n) {
  const auto path = dir / "fsync_probe";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("fsync probe: cannot create " + path.string());
  std::vector<char> page(4096, 'p');
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    if (::pwrite(fd, page.data(), page.size(), static_cast<off_t>(i) * 4096) != 4096 || ::fdatasync(fd) != 0)
      throw std::runtime_error("fsync probe: write or fdatasync failed");
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  ::close(fd);
  std::filesystem::remove(path);
  std::sort(ms.begin(), ms.end());
  return ms;
}

KernelSample SampleKernel() {
  KernelSample s;
  s.at = Clock::now();
  if (FILE* f = std::fopen("/proc/meminfo", "r")) {
    char key[64];
    long long kb = 0;
    while (std::fscanf(f, "%63s %lld kB\n", key, &kb) == 2) {
      if (!std::strcmp(key, "Dirty:")) s.dirty_kb = kb;
      else if (!std::strcmp(key, "Writeback:")) s.writeback_kb = kb;
    }
    std::fclose(f);
  }
  if (FILE* f = std::fopen("/proc/diskstats", "r")) {
    char line[512];
    while (std::fgets(line, sizeof line, f)) {
      unsigned major = 0, minor = 0;
      char name[64];
      unsigned long long v[7] = {0};
      if (std::sscanf(line, "%u %u %63s %llu %llu %llu %llu %llu %llu %llu", &major, &minor, name, &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6]) == 10 &&
          std::strncmp(name, "loop", 4) && std::strncmp(name, "ram", 3) && !std::isdigit(static_cast<unsigned char>(name[std::strlen(name) - 1])))
        s.sectors_written += static_cast<int64_t>(v[6]);  // whole disks only, not their partitions
    }
    std::fclose(f);
  }
  return s;
}

double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Result Run(const std::string& mode, const StimulusSet& set, const std::filesystem::path& dir, int participants, double rate,
           double seconds, int threads, bool warm_sessions, bool staggered, bool attention_flags) {
  const auto db_path = dir / ("bench_" + mode + ".sqlite");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path.string() + suffix);
  StudyConfig config;
  config.pairs_per_hit = 20, config.sentinels_per_hit = 2, config.target_answers_per_stimulus = 1000000;
  config.max_hits_per_participant = 100000;
  config.min_response_ms = 0, config.sentinel_accuracy_threshold = 0;
  if (!attention_flags) config.failed_sentinel_flags_hit = false, config.burst_window_seconds = 0;  // as for honest participants: no flag rows
  config.rate_ip_per_second = 0, config.rate_participant_per_second = 0;
  config.new_sessions_ip_per_minute = 0, config.max_connections_per_address = 0;  // every participant is on 127.0.0.1
  config.threads = threads;
  config.commit_mode = mode == "group" ? CommitMode::kGroup : CommitMode::kPerAnswer;
  StudyStore store(db_path.string(), config);
  store.ImportStimuli(set);
  percal::bench::TakeWalSyncTimes();  // from here on: this mode's syncs
  ServerOptions options;
  options.admin_token = "bench-admin-token";
  StudyServer server(store, set, options);
  const int port = server.Bind("127.0.0.1", 0);
  std::thread server_thread([&] { server.Run(); });
  while (!server.IsRunning()) std::this_thread::sleep_for(std::chrono::milliseconds(1));

  const auto period = std::chrono::duration<double>(participants / rate);
  const auto hit_span = period * config.pairs_per_hit;  // one HIT's answers
  const auto start = Clock::now() + std::chrono::milliseconds(warm_sessions ? 15000 : 1500) +
                     (staggered ? std::chrono::duration_cast<Clock::duration>(hit_span) : Clock::duration::zero());
  const auto stop = start + std::chrono::duration<double>(seconds);
  std::mutex mu;
  std::vector<double> latencies;
  std::vector<std::vector<double>> by_second(static_cast<size_t>(std::ceil(seconds)));
  std::vector<std::string> acked_ids;
  std::atomic<int64_t> retries{0}, hits{0};
  std::atomic<int64_t> session_us{0};
  std::atomic<Clock::time_point> last_ack{start};

  auto participant = [&](int who) {
    pthread_setname_np(pthread_self(), "bench-client");
    httplib::Client client("127.0.0.1", port);
    client.set_keep_alive(true);
    client.set_tcp_nodelay(true);
    client.set_connection_timeout(5);
    client.set_read_timeout(10);
    std::vector<double> my_latencies;
    std::vector<std::pair<size_t, double>> my_seconds;
    std::vector<std::string> my_ids;
    // Only session replies are parsed (the HIT's items); an answer needs only its 200, the
    // acknowledgement that it is durable.
    auto post = [&](const char* path, const std::string& body, bool parse) {
      for (;;) {
        auto r = client.Post(path, body, "application/json");
        if (r && r->status == 200) return parse ? nlohmann::json::parse(r->body) : nlohmann::json();
        if (r && r->status < 500) throw std::runtime_error(std::string(path) + " refused: " + r->body);
        ++retries;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    };
    const std::string me = "bench-" + std::to_string(who);
    std::mt19937_64 rng(static_cast<uint64_t>(who) + 1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    // The first intended answer: within one period of the window's start (lockstep), or at a
    // random point of the HIT's duration before it (staggered: mid-HIT when the window opens).
    auto next = staggered ? start - std::chrono::duration_cast<Clock::duration>(hit_span * unit(rng))
                          : start + std::chrono::duration_cast<Clock::duration>(period * (static_cast<double>(who) / participants));
    if (!warm_sessions) std::this_thread::sleep_until(next - std::chrono::duration_cast<Clock::duration>(period));  // arrivals spread out
    nlohmann::json hit;
    std::string secret;  // the resume secret of the first session: later sessions and answers carry it
    auto session_body = [&] {
      nlohmann::json b{{"recruitment", "lab"}, {"participant", me}};
      if (!secret.empty()) b["secret"] = secret;
      return b.dump();
    };
    auto new_hit = [&] {
      const auto s = post("/api/session", session_body(), true);
      secret = s["secret"].get<std::string>();
      return s["hit"];
    };
    int position = 20;
    if (warm_sessions) {  // the first HIT is created before the timed window
      hit = new_hit();
      position = hit["next_position"];
      ++hits;
    }
    for (int k = 0;; ++k) {
      if (position >= static_cast<int>(hit.is_null() ? 0 : hit["total"].get<int>())) {
        const auto s0 = Clock::now();
        hit = new_hit();
        session_us += std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - s0).count();
        position = hit["next_position"];
        ++hits;
      }
      std::this_thread::sleep_until(next);
      // Latency runs from the intended send time (no coordinated omission): an answer sent
      // late because an earlier reply or the new HIT came late counts that delay too.
      const auto intended = next;
      if (intended >= stop) break;
      next += std::chrono::duration_cast<Clock::duration>(staggered ? period * (0.5 + unit(rng)) : period);
      const std::string id = me + "-" + std::to_string(k);
      const auto body = nlohmann::json{{"client_answer_id", id}, {"hit_id", hit["hit_id"]}, {"position", position},
                                       {"stimulus_id", hit["items"][position]["stimulus_id"]},
                                       {"chosen_side", k % 2 ? "left" : "right"}, {"response_ms", 900}, {"secret", secret}}.dump();
      post("/api/answer", body, false);
      const auto acked_at = Clock::now();
      ++position;
      my_ids.push_back(id);  // every acknowledged answer is checked in the database
      if (intended < start) continue;  // warm-up before the window: not in throughput or latency
      my_latencies.push_back(std::chrono::duration<double, std::milli>(acked_at - intended).count());
      for (auto seen = last_ack.load(); seen < acked_at && !last_ack.compare_exchange_weak(seen, acked_at);) {
      }
      my_seconds.push_back({static_cast<size_t>(std::chrono::duration<double>(intended - start).count()), my_latencies.back()});
    }
    std::lock_guard lock(mu);
    latencies.insert(latencies.end(), my_latencies.begin(), my_latencies.end());
    for (const auto& [second, ms] : my_seconds) by_second.at(second).push_back(ms);
    acked_ids.insert(acked_ids.end(), my_ids.begin(), my_ids.end());
  };
  std::vector<KernelSample> kernel;
  std::atomic<bool> sampling{true};
  std::thread sampler([&] {
    for (; sampling; std::this_thread::sleep_for(std::chrono::milliseconds(20))) kernel.push_back(SampleKernel());
  });
  const double cpu0 = ProcessCpuSeconds();
  std::vector<std::thread> clients;
  for (int i = 0; i < participants; ++i) clients.emplace_back(participant, i);
  for (auto& t : clients) t.join();
  sampling = false;
  sampler.join();
  // Throughput over the time it took to acknowledge what was offered: the window, or longer
  // when the server fell behind and acknowledged the last answers after it.
  const double elapsed = std::max(seconds, std::chrono::duration<double>(last_ack.load() - start).count());
  const double cpu_s = ProcessCpuSeconds() - cpu0;
  const auto commits = server.committer_stats();
  server.Stop();
  server_thread.join();
  const auto checkpointer = store.checkpointer_stats();

  Result r;
  r.mode = mode;
  auto syncs = percal::bench::TakeWalSyncTimes();
  r.wal_sync_ms = std::move(syncs.commits), r.checkpoint_sync_ms = std::move(syncs.checkpoints);
  r.syncs = std::move(syncs.events), r.wal_bytes_written = syncs.wal_bytes_written, r.db_bytes_written = syncs.db_bytes_written;
  r.start = start, r.kernel = std::move(kernel);
  std::sort(r.wal_sync_ms.begin(), r.wal_sync_ms.end());
  std::sort(r.checkpoint_sync_ms.begin(), r.checkpoint_sync_ms.end());
  r.cpu_s = cpu_s, r.commits = commits, r.checkpointer = checkpointer;
  std::error_code ec;
  r.wal_bytes = static_cast<int64_t>(std::filesystem::file_size(db_path.string() + "-wal", ec));
  r.db_bytes = static_cast<int64_t>(std::filesystem::file_size(db_path, ec));
  r.acked = static_cast<int64_t>(latencies.size());  // inside the window
  r.answers_per_s = static_cast<double>(r.acked) / elapsed;
  std::sort(latencies.begin(), latencies.end());
  auto pct = [&](double q) { return latencies.empty() ? 0.0 : latencies[static_cast<size_t>(q * (latencies.size() - 1))]; };
  r.p50_ms = pct(0.5), r.p99_ms = pct(0.99), r.max_ms = latencies.empty() ? 0 : latencies.back();
  for (auto& v : by_second) {
    std::sort(v.begin(), v.end());
    r.p99_by_second.push_back(v.empty() ? 0.0 : v[static_cast<size_t>(0.99 * static_cast<double>(v.size() - 1))]);
  }
  r.retries = retries, r.hits = hits;
  r.session_ms = 1e-3 * static_cast<double>(session_us) / static_cast<double>(std::max<int64_t>(1, hits));
  // Durability check on a fresh connection: every acknowledged answer exactly once.
  std::set<std::string> stored;
  int64_t rows = 0;
  {
    Database db(db_path.string());
    Statement q(db, "SELECT client_answer_id FROM answers");
    while (q.Step()) stored.insert(q.Text(0)), ++rows;
  }
  const std::set<std::string> acked(acked_ids.begin(), acked_ids.end());
  for (const auto& id : acked) r.lost += !stored.count(id);
  r.duplicated = rows - static_cast<int64_t>(stored.size()) + static_cast<int64_t>(acked_ids.size() - acked.size());
  for (const auto& id : stored) r.unacknowledged_rows += !acked.count(id);
  return r;
}

double SecondsFrom(Clock::time_point start, Clock::time_point t) { return std::chrono::duration<double>(t - start).count(); }

// What happened around a slow second: syncs beyond the emulated minimum, checkpoints,
// transactions that waited, the kernel's writeback, from `from` to `to` (window seconds).
void PrintEvents(const Result& r, double from, double to, double min_sync_ms) {
  const double slow_sync = std::max(min_sync_ms, 0.0) + 10;
  for (const auto& e : r.syncs) {
    const double t = SecondsFrom(r.start, e.start);
    if (t >= from && t < to && (e.ms > slow_sync || !e.wal))
      std::printf("    %+7.3f s  sync  %-15s %s %.1f ms\n", t, e.thread.c_str(), e.wal ? "WAL" : "database", e.ms);
  }
  for (const auto& e : r.checkpointer.events) {
    const double t = SecondsFrom(r.start, e.start);
    if (t >= from && t < to && (e.exclusive || e.ms > slow_sync))
      std::printf("    %+7.3f s  checkpoint%s %.1f ms, log %d frames, %d copied\n", t, e.exclusive ? " holding the writer" : "", e.ms,
                  e.log_frames, e.copied_frames);
  }
  for (const auto& e : r.commits.slow_transactions) {
    const double t = SecondsFrom(r.start, e.start);
    if (t >= from && t < to && e.ms > 10)
      std::printf("    %+7.3f s  transaction %.1f ms (%zu writes): %.1f ms waiting for the store's lock, %.1f ms in COMMIT\n", t, e.ms, e.writes,
                  e.lock_wait_ms, e.commit_ms);
  }
  int64_t dirty = 0, writeback = 0, s0 = -1, s1 = 0;
  for (const auto& k : r.kernel) {
    const double t = SecondsFrom(r.start, k.at);
    if (t < from || t >= to) continue;
    dirty = std::max(dirty, k.dirty_kb), writeback = std::max(writeback, k.writeback_kb);
    if (s0 < 0) s0 = k.sectors_written;
    s1 = k.sectors_written;
  }
  std::printf("    kernel: dirty up to %.1f MiB, writeback up to %.1f MiB, %.1f MiB written to the disks (all processes)\n", dirty / 1024.0,
              writeback / 1024.0, s0 < 0 ? 0.0 : static_cast<double>(s1 - s0) * 512.0 / 1048576.0);
}

// Where the tail comes from: the restarts, the slowest syncs, and each second over 50 ms.
void PrintTrace(const Result& r, double min_sync_ms) {
  std::vector<double> db_ms;
  int writer_syncs = 0;  // SQLite syncs a restarted log's header in the writer unless told not to
  for (const auto& e : r.syncs) {
    if (!e.wal) db_ms.push_back(e.ms);
    writer_syncs += e.wal && e.thread == "percal-writer";
  }
  std::sort(db_ms.begin(), db_ms.end());
  std::printf("%s: written: WAL %.1f MiB, database %.1f MiB (the checkpoints' copies); %zu database syncs, p50 %.1f ms, max %.1f ms; "
              "writer waited %.1f ms in all for the store's lock; %d WAL syncs by the writer thread\n",
              r.mode.c_str(), static_cast<double>(r.wal_bytes_written) / 1048576.0, static_cast<double>(r.db_bytes_written) / 1048576.0, db_ms.size(),
              Quantile(db_ms, 0.5), db_ms.empty() ? 0.0 : db_ms.back(), r.commits.costs.lock_wait_ms, writer_syncs);
  std::vector<double> restart_p99;
  for (const auto& e : r.checkpointer.events) {
    const double t = SecondsFrom(r.start, e.start);
    if (!e.exclusive || t < 0 || t >= static_cast<double>(r.p99_by_second.size())) continue;
    restart_p99.push_back(r.p99_by_second[static_cast<size_t>(t)]);
  }
  std::printf("%s: log restarts in the window: %zu; p99 of their seconds:", r.mode.c_str(), restart_p99.size());
  for (double v : restart_p99) std::printf(" %.1f", v);
  std::printf(" ms\n");
  std::vector<const percal::bench::SyncEvent*> slowest;
  for (const auto& e : r.syncs) slowest.push_back(&e);
  std::sort(slowest.begin(), slowest.end(), [](auto* a, auto* b) { return a->ms > b->ms; });
  std::printf("%s: slowest syncs:", r.mode.c_str());
  for (size_t i = 0; i < slowest.size() && i < 5; ++i)
    std::printf(" %.1f ms (%s %s, %+.3f s)%s", slowest[i]->ms, slowest[i]->thread.c_str(), slowest[i]->wal ? "WAL" : "database",
                SecondsFrom(r.start, slowest[i]->start), i + 1 < std::min<size_t>(5, slowest.size()) ? ";" : "");
  std::printf("\n");
  for (size_t s = 0; s < r.p99_by_second.size(); ++s) {
    if (r.p99_by_second[s] < 50) continue;
    std::printf("%s: second %zu, p99 %.1f ms:\n", r.mode.c_str(), s, r.p99_by_second[s]);
    PrintEvents(r, static_cast<double>(s) - 0.3, static_cast<double>(s) + 1.3, min_sync_ms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  int participants = 500, threads = 600;
  double rate = 2500, seconds = 8, fsync_ms = 0;
  bool warm_sessions = false, staggered = true, attention_flags = true;
  std::string modes = "per_answer,group";  // exploration: "group" alone
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--participants")) participants = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rate")) rate = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seconds")) seconds = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--warm-sessions")) warm_sessions = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--modes")) modes = argv[i + 1];
    else if (!std::strcmp(argv[i], "--attention-flags") && (!std::strcmp(argv[i + 1], "on") || !std::strcmp(argv[i + 1], "off")))
      attention_flags = !std::strcmp(argv[i + 1], "on");
    else if (!std::strcmp(argv[i], "--fsync-ms") && std::atof(argv[i + 1]) >= 0) fsync_ms = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--arrivals") && (!std::strcmp(argv[i + 1], "staggered") || !std::strcmp(argv[i + 1], "lockstep")))
      staggered = !std::strcmp(argv[i + 1], "staggered");
    else return std::fprintf(stderr, "unknown option %s\n", argv[i]), 2;
  }
  percal::bench::InstallSyncTimingVfs(fsync_ms);
  const auto dir = percal::study_server::testing::FreshTempDir("bench_server");
  percal::study_server::testing::SyntheticSetOptions so;
  so.trials = 3000, so.sentinels = 60, so.write_images = false;
  const auto set = StimulusSet::Load(percal::study_server::testing::WriteSyntheticSet(dir / "set", so));
  double load_before[3] = {0, 0, 0};
  getloadavg(load_before, 3);
  std::printf("bench_server: %d participants, offered %.0f answers/s, %.0f s per mode, %d server threads, %u cores, warm sessions %d, "
              "arrivals %s, attention flags %s\n",
              participants, rate, seconds, threads, std::thread::hardware_concurrency(), warm_sessions ? 1 : 0,
              staggered ? "staggered" : "lockstep", attention_flags ? "on" : "off");
  // With sched_autogroup (Linux' default for desktop kernels) CPU is shared between sessions
  // first, and nice only orders the threads inside one: other sessions' jobs at nice 19 still
  // take their session's share. The line says how this run was scheduled.
  {
    std::string autogroup = "none";
    if (FILE* f = std::fopen("/proc/self/autogroup", "r")) {
      char line[128] = {0};
      if (std::fgets(line, sizeof line, f)) autogroup = std::string(line, strcspn(line, "\n"));
      std::fclose(f);
    }
    std::printf("scheduling: autogroup %s (/proc/self/autogroup; raise it with setsid and echo -20 > /proc/self/autogroup)\n", autogroup.c_str());
  }
  const auto probe = FsyncProbe(dir, 200);
  std::printf("yardstick: fsync probe (4 KiB write + fdatasync on the benchmark's folder, 200 times): median %.2f ms, p90 %.2f ms, "
              "p99 %.2f ms; emulated minimum sync time (--fsync-ms) %.1f ms\n",
              Quantile(probe, 0.5), Quantile(probe, 0.9), Quantile(probe, 0.99), fsync_ms);
  std::vector<Result> results;
  for (const char* mode : {"per_answer", "group"})
    if (modes.find(mode) != std::string::npos) results.push_back(Run(mode, set, dir, participants, rate, seconds, threads, warm_sessions, staggered, attention_flags));
  auto writer_us_per_answer = [](const Result& r) {
    const auto& c = r.commits;
    return c.costs.answers ? 1e3 * (c.cpu_ms - c.costs.start_cpu_ms) / static_cast<double>(c.costs.answers) : 0.0;
  };
  std::printf("\n| mode | acked answers/s | p50 ms | p99 ms | max ms | lost | duplicated | stored unacked | retries | HITs | mean HIT start ms "
              "| writer CPU us/answer | WAL fsync p50 / p99 ms | answers/s vs baseline | p99 vs baseline |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : results) {
    const std::string cpu = r.commits.transactions ? std::to_string(static_cast<int>(std::lround(writer_us_per_answer(r)))) : "-";
    std::printf("| %s%s | %.0f | %.2f | %.2f | %.1f | %lld | %lld | %lld | %lld | %lld | %.1f | %s | %.2f / %.2f | %.2fx | %.2fx |\n", r.mode.c_str(),
                r.mode == "per_answer" ? " (baseline)" : "", r.answers_per_s, r.p50_ms, r.p99_ms, r.max_ms,
                static_cast<long long>(r.lost), static_cast<long long>(r.duplicated), static_cast<long long>(r.unacknowledged_rows),
                static_cast<long long>(r.retries), static_cast<long long>(r.hits), r.session_ms, cpu.c_str(), Quantile(r.wal_sync_ms, 0.5),
                Quantile(r.wal_sync_ms, 0.99), r.answers_per_s / results[0].answers_per_s, r.p99_ms / results[0].p99_ms);
  }
  for (const auto& r : results)
    if (r.commits.transactions > 0)
      std::printf("%s: %lld transactions (%.2f WAL syncs each), %.1f writes each, %.2f ms mean, %.1f ms max, writer busy %.0f ms (CPU %.0f ms); "
                  "process CPU %.1f s\n",
                  r.mode.c_str(), static_cast<long long>(r.commits.transactions),
                  static_cast<double>(r.wal_sync_ms.size()) / static_cast<double>(r.commits.transactions),
                  static_cast<double>(r.commits.writes) / static_cast<double>(r.commits.transactions),
                  r.commits.busy_ms / static_cast<double>(r.commits.transactions), r.commits.max_ms, r.commits.busy_ms, r.commits.cpu_ms, r.cpu_s);
    else
      std::printf("%s: process CPU %.1f s\n", r.mode.c_str(), r.cpu_s);
  for (const auto& r : results) {
    std::printf("%s: %zu WAL syncs by commits, p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms (as timed in the VFS, emulated minimum "
                "included); %zu more by the checkpointer's thread, p50 %.2f ms\n",
                r.mode.c_str(), r.wal_sync_ms.size(), Quantile(r.wal_sync_ms, 0.5), Quantile(r.wal_sync_ms, 0.9), Quantile(r.wal_sync_ms, 0.99),
                r.wal_sync_ms.empty() ? 0.0 : r.wal_sync_ms.back(), r.checkpoint_sync_ms.size(), Quantile(r.checkpoint_sync_ms, 0.5));
    const auto& k = r.checkpointer;
    std::printf("%s: WAL file %.1f MiB, database %.1f MiB after the mode; longest log %.1f MiB; %lld checkpoints, %lld of them "
                "holding the writer (log restarts), %.1f ms mean, %.1f ms max\n",
                r.mode.c_str(), static_cast<double>(r.wal_bytes) / 1048576.0, static_cast<double>(r.db_bytes) / 1048576.0,
                static_cast<double>(k.max_log_frames) * 4096.0 / 1048576.0, static_cast<long long>(k.checkpoints),
                static_cast<long long>(k.exclusive), k.exclusive ? k.exclusive_ms / static_cast<double>(k.exclusive) : 0.0, k.max_exclusive_ms);
    const auto& c = r.commits;
    if (!c.transactions) continue;
    if (c.syncs)
      std::printf("%s: pipelined sync: %lld WAL syncs by the sync thread, %.2f ms mean, %.2f transactions and %.1f writes acknowledged "
                  "by each\n",
                  r.mode.c_str(), static_cast<long long>(c.syncs), c.sync_ms / static_cast<double>(c.syncs),
                  static_cast<double>(c.transactions) / static_cast<double>(c.syncs), static_cast<double>(c.writes) / static_cast<double>(c.syncs));
    std::vector<double> commit_ms = c.commit_ms;
    std::sort(commit_ms.begin(), commit_ms.end());
    std::printf("%s: writer CPU %.1f us per answer (%lld answers; of which %.1f us in COMMIT, writing the WAL), %.0f us per HIT start "
                "(%lld starts); COMMIT p50 %.2f ms, p99 %.2f ms\n",
                r.mode.c_str(), writer_us_per_answer(r), static_cast<long long>(c.costs.answers),
                c.costs.answers ? 1e3 * c.costs.commit_cpu_ms / static_cast<double>(c.costs.answers) : 0.0, c.costs.starts ? 1e3 * c.costs.start_cpu_ms / static_cast<double>(c.costs.starts) : 0.0,
                static_cast<long long>(c.costs.starts), Quantile(commit_ms, 0.5), Quantile(commit_ms, 0.99));
    // Group sizes in powers of two: share of transactions and of writes.
    std::printf("%s: group sizes (writes per transaction): ", r.mode.c_str());
    for (size_t lo = 1; lo < c.group_sizes.size(); lo *= 2) {
      int64_t n = 0, w = 0;
      for (size_t k = lo; k < std::min(2 * lo, c.group_sizes.size()); ++k) n += c.group_sizes[k], w += c.group_sizes[k] * static_cast<int64_t>(k);
      if (n) std::printf("%zu-%zu: %.1f%% of transactions, %.1f%% of writes; ", lo, 2 * lo - 1, 100.0 * static_cast<double>(n) / static_cast<double>(c.transactions),
                         100.0 * static_cast<double>(w) / static_cast<double>(c.writes));
    }
    std::printf("max %zu\n", c.group_sizes.empty() ? size_t{0} : c.group_sizes.size() - 1);
  }
  for (const auto& r : results) {
    std::printf("%s: p99 ms by second of the window:", r.mode.c_str());
    for (double ms : r.p99_by_second) std::printf(" %.1f", ms);
    std::printf("\n");
  }
  for (const auto& r : results) PrintTrace(r, fsync_ms);
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3)
    std::printf("load average (1, 5, 15 min) before: %.2f %.2f %.2f, after the runs (counting this process' threads): %.2f %.2f %.2f\n",
                load_before[0], load_before[1], load_before[2], load[0], load[1], load[2]);
  const auto& g = results.back();
  const bool cpu_ok = g.commits.transactions == 0 || writer_us_per_answer(g) <= 30;
  const bool ok = g.answers_per_s >= 2000 && g.p99_ms < 50 && g.lost == 0 && g.duplicated == 0 && cpu_ok;
  std::printf("\ntarget (%s): >= 2000 answers/s, p99 < 50 ms, 0 lost, 0 duplicated, writer CPU <= 30 us per answer: %s\n", g.mode.c_str(),
              ok ? "MET" : "NOT MET");
  std::filesystem::remove_all(dir);
  return ok ? 0 : 1;
}
