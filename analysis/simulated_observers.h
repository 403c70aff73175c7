// Simulated observers for closed-loop validation and demos. Their chance of choosing the
// ground-truth image follows a known measure surface m (lapse-free, a share in [0.5, 1]) plus
// a lapse rate:   share = lapse / 2 + (1 - lapse) m(parameter, value, error).
// Families of m (TruthFamily), with R the larger end of the error range and t in [-1, 1] the
// normalised value:
//   kSlopes    m = min(1, 0.5 + |e| / (2 w(v))), w(v) = w0 R exp(b t + c t^2) per error sign
//              (no tolerance zone, every row reaches 100 %);
//   kWeibull   m = 0.5 + (P(v) - 0.5) (1 - exp(-(|e| / a(v))^k)), k = 3: a soft tolerance
//              zone, a ramp and a plateau P(v) below 100 % that changes with the value;
//   kPiecewise m = 50 % up to a sharp tolerance T(v), a straight ramp of width W(v) up to a
//              plateau P(v) below 100 %, flat beyond (hard kinks; the calibration's held-out
//              family, bench/calibrate_intervals);
//   kMeasure   a measure file (e.g. the authors' planes), evaluated as measure/ does, with
//              value and error clamped into the grid's range (the edge rows continue).
// Any family but kMeasure can be made rough (`roughness` > 0): a seeded N(0, roughness) pp
// jitter drawn per node of the 15 x 15 measure grid, bilinear between nodes, added to m and
// clamped to [50, 100] %: truths whose rows differ from node to node as an estimated grid's do
// (the interval calibration's rough held-out family).
// Any family but kMeasure can have dips (`dips`): rows whose excess over 50 % is scaled by
// 1 - depth x a triangle in the value, one node spacing wide on each side by default (a single row
// below its neighbours, as the authors' pitch row at 0.143: 64 % between rows at 78 %; the
// kinked held-out family of the interval calibration).
// Sentinels are answered right with probability 1 - lapse / 2 (they are obvious), random
// clickers answer everything at random. Several perturbed parameters combine by probability
// summation over the per-parameter detection rates d = 2 m - 1.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "analysis/response_table.h"
#include "measure/measure_model.h"
#include "measure/plane_evaluator.h"

namespace percal::analysis {

enum class TruthFamily { kSlopes, kWeibull, kPiecewise, kMeasure };

struct TruthSurface {
  TruthFamily family = TruthFamily::kSlopes;
  // [parameter][side: 0 negative, 1 positive] = {w0, b, c}
  std::array<std::array<std::array<double, 3>, 2>, 4> width = {{
      {{{0.6, 0.3, 0.2}, {0.5, -0.3, 0.1}}},    // pitch
      {{{0.55, 0.4, 0.0}, {0.55, -0.4, 0.0}}},  // roll
      {{{1.2, 0.2, 0.2}, {0.7, -0.2, 0.0}}},    // hfov
      {{{1.0, 0.3, 0.0}, {0.6, 0.2, 0.1}}},     // xi
  }};
  // kWeibull: [parameter][side] = {P at t = -1, 0, 1 (quadratic through them), a / R at
  // t = -1, 0, 1}.
  std::array<std::array<std::array<double, 6>, 2>, 4> weibull = {{
      {{{0.80, 0.92, 0.72, 0.35, 0.25, 0.40}, {0.75, 0.90, 0.80, 0.40, 0.22, 0.30}}},  // pitch
      {{{0.97, 0.90, 0.82, 0.30, 0.35, 0.45}, {0.82, 0.90, 0.97, 0.45, 0.35, 0.30}}},  // roll
      {{{0.70, 0.78, 0.88, 0.55, 0.45, 0.35}, {0.90, 0.80, 0.72, 0.35, 0.40, 0.50}}},  // hfov
      {{{0.85, 0.80, 0.75, 0.50, 0.45, 0.40}, {0.78, 0.88, 0.95, 0.45, 0.35, 0.30}}},  // xi
  }};
  // kPiecewise: [parameter][side] = {P, T / R, W / R, each at t = -1, 0, 1 (quadratic)}.
  std::array<std::array<std::array<double, 9>, 2>, 4> piecewise = {{
      {{{0.88, 0.95, 0.78, 0.06, 0.02, 0.10, 0.45, 0.35, 0.55}, {0.70, 0.85, 0.92, 0.10, 0.04, 0.02, 0.50, 0.40, 0.30}}},  // pitch
      {{{0.92, 0.86, 0.95, 0.15, 0.12, 0.08, 0.40, 0.50, 0.35}, {0.95, 0.86, 0.92, 0.08, 0.12, 0.15, 0.35, 0.50, 0.40}}},  // roll
      {{{0.80, 0.90, 0.75, 0.10, 0.05, 0.10, 0.50, 0.40, 0.60}, {0.75, 0.85, 0.95, 0.05, 0.08, 0.12, 0.45, 0.55, 0.40}}},  // hfov
      {{{0.90, 0.80, 0.70, 0.10, 0.15, 0.20, 0.50, 0.45, 0.40}, {0.72, 0.82, 0.92, 0.20, 0.12, 0.06, 0.45, 0.40, 0.35}}},  // xi
  }};
  std::shared_ptr<const measure::Measure> measure;            // kMeasure
  std::shared_ptr<const measure::MeasureEvaluator> evaluator;  // kMeasure, built from `measure`
  double lapse = 0.04;
  double roughness = 0;        // pp, the SD of the per-node jitter (0: none)
  uint64_t roughness_seed = 1;
  struct Dip {
    int parameter = 0;           // ParameterIndex
    double value = 0;            // where, as a fraction of the value range (0: its start, 1: its end)
    double depth = 0.5;          // the excess over 50 % is scaled by 1 - depth at the centre
    double half_width = 1.0 / 14;  // fraction of the value range (1 / 14: one node spacing)
  };
  std::vector<Dip> dips;

  // The lapse-free measure in percent.
  double Percent(Parameter p, double value, double error) const;
  // Chance of choosing the ground truth for a stimulus (lapses included); `sensitivity`
  // scales every slope (a group effect).
  double ChoiceProbability(const StimulusInfo& s, double sensitivity = 1.0) const;
};

// The authors' planes (or any measure file) as a true observer.
TruthSurface TruthFromMeasure(const measure::Measure& m, double lapse);

// The closed loop's true observers from outside the fit's family, each with a 5 % lapse: the
// authors' planes ("authors", when `planes_dir` holds pitch_plane.json) and the soft-tolerance
// Weibull family with plateaus below 100 % ("Weibull"). One list for the closed-loop test and
// the closed-loop benchmarks; a caller that needs both can tell from the size.
std::vector<std::pair<std::string, TruthSurface>> ClosedLoopTruths(const std::string& planes_dir);

struct SimulationOptions {
  int stimuli = 10000;
  int answers_per_stimulus = 11;
  std::map<std::string, int> answers_per_experiment;  // overrides answers_per_stimulus
  int answers_per_hit = 100;
  double multi_parameter_share = 0.1;  // trials with 2 or 3 perturbed parameters
  double sentinel_share = 0.05;
  double rejected_participant_share = 0.05;  // random clickers (marked rejected when server_flags)
  double flagged_answer_share = 0.02;        // random answers at 300 ms (too fast; marked flagged when server_flags)
  // Write the server's verdicts (flagged, participant_rejected) as they are simulated; false
  // leaves them out, like an export from another platform (analyze applies the rules).
  bool server_flags = true;
  double indoor_sensitivity = 1.0;           // slope factor for indoor scenes (a group effect)
  uint64_t seed = 1;
  TruthSurface truth;
};

// The closed loop's answers at the paper's counts, `scale` times the answers (analysis/README.md
// "Closed-loop validation"): HITs of 20 pairs, 10 % random clickers, 2 % too-fast answers, no
// server verdicts (analyze applies the attention rules), per image 15 x scale raw exp1 and
// 28 x scale raw exp2 answers, so that about 124.7k exp1 and 24 x 200 exp2 answers survive
// filtering at scale 1. For SimulateAnswers on a design drawn by `percal design`.
SimulationOptions PaperScaleSimulation(const TruthSurface& truth, int scale, uint64_t seed);

// The stimulus design only (trials and sentinels with their metadata).
std::vector<StimulusInfo> SimulateStimuli(const SimulationOptions& options);

// A whole study: stimuli, participants, HITs and answers, as if read from the export.
ResponseTable SimulateStudy(const SimulationOptions& options);
// The same for a given design (options.stimuli is ignored).
ResponseTable SimulateAnswers(std::vector<StimulusInfo> stimuli, const SimulationOptions& options);

}  // namespace percal::analysis
