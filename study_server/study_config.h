// Study parameters and participant-facing texts, read from a JSON config file.
// Every key is optional; defaults are below and documented in study_server/README.md
// (example: study_server/example_config.json).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace percal::study_server {

enum class CommitMode { kGroup, kPerAnswer };

nlohmann::json DefaultTexts();

struct StudyConfig {
  // hit
  int pairs_per_hit = 20;                 // including the sentinels
  int sentinels_per_hit = 2;
  int target_answers_per_stimulus = 11;   // valid answers wanted per trial stimulus
  int hit_timeout_minutes = 60;           // an in-flight HIT stops counting after this much inactivity
  int reservation_minutes = 10;           // ... and a new HIT with no answer yet after this long
  int max_hits_per_participant = 1;       // 1: one person takes the study once
  uint64_t seed = 1;                      // assignment, positions and sides

  // checks (attention)
  bool failed_sentinel_flags_hit = true;
  double min_response_ms = 400;           // faster answers are flagged "too_fast"
  double sentinel_accuracy_threshold = 0.75;  // participant rejected below this ...
  int min_sentinels_for_rejection = 2;        // ... once this many sentinels are answered
  double burst_window_seconds = 60;       // answers this close to a failed sentinel are flagged

  // client
  int min_window_width = 900;
  int min_window_height = 500;
  bool block_mobile = true;
  int retry_initial_ms = 300;
  int retry_max_ms = 5000;
  // Images show at their native size (CSS pixels) times at most this; smaller only when the
  // window is too narrow for two side by side. 1: never scaled up.
  double max_image_scale = 1.0;

  // recruitment
  std::string prolific_completion_url = "https://app.prolific.com/submissions/complete";
  std::string prolific_completion_code = "C0MPLETE";
  std::string prolific_failed_code = "CHECKFAIL";
  // Origins (https://host[:port]) turkSubmitTo may name; the old key mturk_submit_prefixes is read as an alias.
  std::vector<std::string> mturk_submit_origins = {"https://www.mturk.com", "https://workersandbox.mturk.com"};

  // server
  CommitMode commit_mode = CommitMode::kGroup;
  int threads = 512;                      // one per open connection (asleep in poll() while idle)
  int max_body_bytes = 16 * 1024;
  int max_connections_per_address = 128;  // 0: no limit; trusted proxies are not limited
  int request_timeout_seconds = 10;       // a request must arrive within this from its first byte
  int keep_alive_seconds = 2;             // idle time before a keep-alive connection closes
  int keep_alive_requests = 100;          // requests per connection
  std::vector<std::string> trusted_proxies;  // peers whose X-Forwarded-For is believed
  double rate_ip_per_second = 30, rate_ip_burst = 120;           // 0 disables
  double rate_participant_per_second = 10, rate_participant_burst = 40;
  double new_sessions_ip_per_minute = 2, new_sessions_ip_burst = 30;  // sessions without a secret
  // The WAL's length (4 KiB frames) at which the checkpointer restarts it: 256 MiB. Not a key
  // of the config file; tests set it low to restart the log often. Schema 9 writes 4-8 KB of
  // log per answer in bench_server (96 % of its answers flagged) and 0.2-3 KB with no flags, so
  // at 2,500 answers/s the log restarts every 13-27 s, or every 36 s to a few minutes. A restart
  // holds the writer for a WAL sync, the copy of the last frames and a database sync
  // (wal_checkpointer.h), so the answers that arrive meanwhile wait that much longer. At 32 MiB
  // (a restart every 1-2 s) that was about 2 % of the answers (bench_server, 2026-12-22, when the
  // first COMMIT after a restart also synced the new header).
  int wal_restart_frames = 65536;

  // Texts shown to participants (plain text; paragraphs are arrays).
  nlohmann::json texts = DefaultTexts();

  // Parses a config; throws std::invalid_argument naming the bad key.
  static StudyConfig FromJson(const nlohmann::json& j);
  static StudyConfig FromFile(const std::string& path);
  // Empty when valid, otherwise what is wrong.
  std::string Check() const;
  // What the web client needs (no secrets).
  nlohmann::json PublicJson() const;
};

}  // namespace percal::study_server
