// The crash test: `percal serve` as a real process under load from concurrent participants,
// killed with SIGKILL, restarted on the same database. Every answer acknowledged before the
// kill must be on disk, and after the clients' retries every answer is stored exactly once.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include "study_server/sqlite_database.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace {

class ServeProcess {
 public:
  ServeProcess(const std::filesystem::path& set, const std::filesystem::path& db, const std::filesystem::path& config) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], 1);
      close(fds[0]);
      const std::string percal = std::string(PERCAL_BINARY_DIR) + "/bin/percal";
      execl(percal.c_str(), percal.c_str(), "serve", set.c_str(), "--db", db.c_str(), "--config", config.c_str(), "--port", "0",
            "--admin-token", "crash-test-token", static_cast<char*>(nullptr));
      std::perror("exec percal");
      _exit(127);
    }
    close(fds[1]);
    out_ = fdopen(fds[0], "r");
    char line[512];
    while (std::fgets(line, sizeof line, out_)) {
      if (const char* p = std::strstr(line, "listening on http://127.0.0.1:")) {
        port_ = std::atoi(p + std::strlen("listening on http://127.0.0.1:"));
        break;
      }
    }
    if (port_ <= 0) throw std::runtime_error("percal serve did not start");
  }
  ~ServeProcess() {
    if (pid_ > 0) Signal(SIGTERM);
    if (out_) std::fclose(out_);
  }
  int port() const { return port_; }
  // Sends `sig` and reaps the process; returns its wait status.
  int Signal(int sig) {
    kill(pid_, sig);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int port_ = 0;
};

std::set<std::string> StoredIds(const std::filesystem::path& db_path, int64_t* rows) {
  Database db(db_path.string());
  Statement q(db, "SELECT client_answer_id FROM answers");
  std::set<std::string> ids;
  *rows = 0;
  while (q.Step()) ids.insert(q.Text(0)), ++*rows;
  return ids;
}

TEST(CrashTest, KillNineUnderLoadLosesNoAcknowledgedAnswer) {
  const auto dir = FreshTempDir("crash");
  const auto set = WriteSyntheticSet(dir / "set", {200, 10});
  const auto db = dir / "study.sqlite";
  const auto config = dir / "study.json";
  std::ofstream(config) << R"({"hit": {"pairs_per_hit": 20, "sentinels_per_hit": 2, "target_answers_per_stimulus": 1000,
                               "max_hits_per_participant": 2},
                               "checks": {"sentinel_accuracy_threshold": 0},
                               "server": {"rate_ip_per_second": 0, "rate_participant_per_second": 0,
                                          "new_sessions_ip_per_minute": 0, "max_connections_per_address": 0}})";

  auto server = std::make_unique<ServeProcess>(set, db, config);
  std::atomic<int> port{server->port()};
  std::mutex mu;
  std::set<std::string> acked;
  std::atomic<int> acked_count{0};
  constexpr int kParticipants = 24, kHitsEach = 2, kPairs = 20;

  auto participant = [&](int who) {
    int client_port = 0;
    std::unique_ptr<httplib::Client> client;
    auto post = [&](const char* path, const nlohmann::json& body) -> nlohmann::json {
      for (int attempt = 0;; ++attempt) {  // retry with backoff until the server answers 200
        if (client_port != port.load()) {
          client_port = port.load();
          client = std::make_unique<httplib::Client>("127.0.0.1", client_port);
          client->set_connection_timeout(1);
          client->set_read_timeout(5);
        }
        auto r = client->Post(path, body.dump(), "application/json");
        if (r && r->status == 200) return nlohmann::json::parse(r->body);
        if (r && r->status < 500 && r->status != 429) throw std::runtime_error(std::string(path) + ": " + r->body);
        std::this_thread::sleep_for(std::chrono::milliseconds(std::min(200, 10 << std::min(attempt, 5))));
      }
    };
    char secret[33];
    std::snprintf(secret, sizeof secret, "%032x", who + 1);  // the client's resume secret: a retried first session is the same one
    for (int h = 0; h < kHitsEach; ++h) {
      const auto s = post("/api/session", {{"recruitment", "lab"}, {"participant", "crash-" + std::to_string(who)}, {"secret", secret}});
      ASSERT_EQ(s["status"], "active") << s.dump();
      const auto& hit = s["hit"];
      for (int p = hit["next_position"]; p < kPairs; ++p) {
        const std::string id = "crash-" + std::to_string(who) + "-" + hit["hit_id"].get<std::string>().substr(0, 8) + "-" + std::to_string(p);
        const auto ack = post("/api/answer", {{"client_answer_id", id}, {"hit_id", hit["hit_id"]}, {"position", p},
                                              {"stimulus_id", hit["items"][p]["stimulus_id"]}, {"chosen_side", p % 2 ? "left" : "right"},
                                              {"response_ms", 800}, {"secret", secret}});
        ASSERT_EQ(ack["position"], p);
        std::lock_guard lock(mu);
        acked.insert(id);
        ++acked_count;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int i = 0; i < kParticipants; ++i) threads.emplace_back(participant, i);

  while (acked_count.load() < 300) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const int status = server->Signal(SIGKILL);
  std::set<std::string> acked_before_kill;
  {
    std::lock_guard lock(mu);
    acked_before_kill = acked;
  }
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  int64_t rows = 0;
  const auto after_kill = StoredIds(db, &rows);
  for (const auto& id : acked_before_kill) EXPECT_TRUE(after_kill.count(id)) << "acknowledged answer lost: " << id;
  std::printf("crash test: %zu answers acknowledged before kill -9, %zu on disk after it\n", acked_before_kill.size(), after_kill.size());
  EXPECT_LT(acked_before_kill.size(), static_cast<size_t>(kParticipants * kHitsEach * kPairs)) << "the kill came too late to test anything";

  server = std::make_unique<ServeProcess>(set, db, config);  // same database, new port
  port = server->port();
  for (auto& t : threads) t.join();
  server.reset();

  const auto final_ids = StoredIds(db, &rows);
  EXPECT_EQ(acked.size(), static_cast<size_t>(kParticipants * kHitsEach * kPairs));
  EXPECT_EQ(final_ids, acked) << "every answer exactly once, none unacknowledged";
  EXPECT_EQ(rows, static_cast<int64_t>(acked.size())) << "duplicated rows";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
