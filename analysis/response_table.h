// The study's answers in memory, as read from the `answers_export` view or its CSV
// (columns: docs/formats.md). Stimulus metadata is stored once per stimulus; answers are
// compact rows indexing into the participant, HIT and stimulus tables.
//
// Units follow the measure (measure/measure_model.h): per parameter, the ground-truth value
// and the error (object's camera minus ground truth) are
//   pitch  horizon midpoint, measure units (+0.5 top edge, -0.5 bottom edge)
//   roll   degrees            hfov  degrees            xi  unitless
// Missing numeric fields are NaN; indoor is -1 when unknown.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "common/stimulus_labels.h"
#include "measure/measure_model.h"

namespace percal::analysis {

using measure::Parameter;

inline int ParameterIndex(Parameter p) { return static_cast<int>(p); }

struct StimulusInfo {
  std::string id;
  common::StimulusKind kind = common::StimulusKind::kTrial;
  std::string experiment;  // the export's label: "exp1", "exp2a", ... (common/stimulus_labels.h) or another study's own
  std::array<double, 4> gt_value{};  // indexed by ParameterIndex, measure units (above)
  std::array<double, 4> error{};     // estimate - ground truth, measure units
  uint8_t perturbed_mask = 0;        // bit ParameterIndex(p) set when p was perturbed on purpose
  std::string object;
  std::string scene_type;
  std::string panorama;
  int indoor = -1;
  double object_height_fraction = 0;
  double mean_brightness = 0;
  double insertion_x = 0;
  double image_width = 0;  // from the stimulus manifest when given, else NaN

  bool IsTrial() const { return kind == common::StimulusKind::kTrial; }
  int PerturbedCount() const { return __builtin_popcount(perturbed_mask); }
  bool Perturbs(Parameter p) const { return perturbed_mask & (1u << ParameterIndex(p)); }
  // The single perturbed parameter of a one-parameter trial; -1 otherwise.
  int SingleParameter() const {
    return IsTrial() && PerturbedCount() == 1 ? __builtin_ctz(perturbed_mask) : -1;
  }
};

struct AnswerRecord {
  int32_t participant = 0;  // index into ResponseTable::participant_ids
  int32_t hit = 0;          // index into ResponseTable::hit_ids
  int32_t stimulus = 0;     // index into ResponseTable::stimuli
  uint8_t chose_gt = 0;
  uint8_t flagged = 0;
  uint8_t participant_rejected = 0;
  float response_ms = 0;
  double answered_at_ms = std::numeric_limits<double>::quiet_NaN();  // ms since the epoch, NaN if unknown
};

struct ResponseTable {
  std::vector<std::string> participant_ids;
  std::vector<std::string> hit_ids;
  std::vector<StimulusInfo> stimuli;
  std::vector<AnswerRecord> answers;
  bool simulated = false;  // the source says its answers are simulated (DB meta `simulated`)
  std::string source;      // path it was read from
  // The source carried the server's `flagged` and `participant_rejected` columns; when it
  // did not, analyze applies the attention rules itself (attention_rules.h).
  bool server_flags = true;
  std::string attention_source = "the study server's flags";
};

}  // namespace percal::analysis
