// Simulated participants playing a running study server through its HTTP API
// (study_server/study_server.h): POST /api/session as a lab participant, then for each
// pair of the HIT fetch the two images, tell which one is the ground truth by comparing
// their bytes with SET's ground-truth image (an observer that looks), choose it with the
// probability of the truth (simulated_observers.h, or a measure file's combined
// prediction plus a lapse rate), and POST /api/answer. 429 replies are retried after a pause.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "analysis/simulated_observers.h"

namespace percal::simulation {

struct HttpParticipantsOptions {
  std::string url = "http://localhost:8080";
  std::string stimulus_set;          // the folder the server serves (manifest.jsonl + images/)
  int participants = 10;
  int hits_per_participant = 1;
  double random_clicker_share = 0;   // participants answering at random (fail sentinels)
  std::string measure_path;          // empty: TruthSurface below; else a measure file + truth.lapse
  analysis::TruthSurface truth;
  uint64_t seed = 1;
  std::string id_prefix = "sim";
  // The server's admin token: sent as a bearer token, it marks the participants as the study's
  // own simulation (exempt from the per-address limit on new participants; the server keeps
  // their reported response times instead of timing their instant answers itself).
  std::string admin_token;
};

struct HttpParticipantsReport {
  int participants = 0, hits = 0, answers = 0;
  std::vector<std::pair<std::string, bool>> choices;  // (stimulus id, chose the ground truth), as posted
  int retries = 0;
  int undefined_truth = 0;  // pairs the measure file does not cover (answered at chance)
};

// Throws std::runtime_error when the server cannot be reached or replies with an error
// other than 429.
HttpParticipantsReport RunHttpParticipants(const HttpParticipantsOptions& options);

}  // namespace percal::simulation
