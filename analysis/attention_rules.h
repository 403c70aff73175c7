// The study's attention checks applied offline to raw answer rows, so that an export from
// another platform (jsPsych, a spreadsheet with the columns of docs/formats.md) gets the same
// filtering as answers collected by `percal serve`. The rules and their defaults are the
// server's (study_server/study_store.h, CHECKS; study_server/study_config.h, "checks"):
//   too_fast                    response_ms below min_response_ms;
//   failed_sentinel             a wrong sentinel answer flags every answer of its HIT;
//   burst_near_failed_sentinel  the participant's answers in other HITs within
//                               burst_window_seconds of a failed sentinel (needs answered_at);
//   rejection                   after each of a participant's sentinel answers, in time
//                               order, once at least min_sentinels_for_rejection are answered,
//                               accuracy below sentinel_accuracy_threshold rejects the
//                               participant for good (all their answers).
// Answers are ordered by answered_at when every row has one, else by file order.
#pragma once

#include <string>

#include "analysis/response_table.h"

namespace percal::analysis {

struct AttentionRules {
  double min_response_ms = 400;
  bool failed_sentinel_flags_hit = true;
  double burst_window_seconds = 60;
  double sentinel_accuracy_threshold = 0.75;
  int min_sentinels_for_rejection = 2;
};

struct AttentionOutcome {
  long flagged_answers = 0;       // answers flagged by at least one rule
  int rejected_participants = 0;
  bool used_times = false;        // answered_at was available (burst rule applied)
};

// Overwrites every answer's `flagged` and `participant_rejected` with the rules' verdict.
AttentionOutcome ApplyAttentionRules(ResponseTable& table, const AttentionRules& rules);

}  // namespace percal::analysis
