// The columns of the study database's `answers_export` view (docs/formats.md), in order, as
// the current schema (kStudySchemaVersion) defines them. This is the one list: the export
// selects these columns, the simulated study writes them, and the tests compare the view
// against it. The view's SQL in study_server/schema.cc repeats the names because old
// migrations are history and stay as they were written; the ServerApi export test checks
// that the view still yields exactly this list.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace percal::storage {

inline constexpr std::array<std::string_view, 38> kAnswersExportColumns = {
    "answer_id", "client_answer_id", "participant_id", "recruitment", "worker_id", "hit_id", "stimulus_id", "kind",
    "experiment", "position", "gt_side", "chosen_side", "chose_gt", "response_ms", "answered_at", "flagged",
    "flag_reasons", "participant_rejected", "gt_pitch_deg", "gt_roll_deg", "gt_hfov_deg", "gt_xi",
    "gt_horizon_midpoint", "d_pitch_deg", "d_roll_deg", "d_hfov_deg", "d_xi", "d_horizon_midpoint", "perturbed",
    "object", "object_height_fraction", "mean_brightness", "scene_type", "indoor", "insertion_x", "insertion_y",
    "panorama", "server_response_ms"};

// "answer_id, client_answer_id, ..." for a SELECT.
inline std::string AnswersExportColumnList() {
  std::string out;
  for (std::string_view c : kAnswersExportColumns) out += (out.empty() ? "" : ", ") + std::string(c);
  return out;
}

}  // namespace percal::storage
