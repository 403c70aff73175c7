#include "analysis/simulated_observers.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ctime>
#include <numeric>
#include <random>
#include <stdexcept>

#include "analysis/parameter_axes.h"
#include "measure/reference_import.h"

namespace percal::analysis {

namespace {

const char* const kObjects[] = {"cone", "bunny", "chair"};
const char* const kSceneTypes[] = {"built", "natural"};

double Uniform(std::mt19937_64& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

// An error for `value` within the error range whose estimate stays physically possible.
double DrawError(std::mt19937_64& rng, const ParameterAxes& ax, double value) {
  const double lo = std::max(ax.error_min, ax.estimate_min - value + 1e-9);
  const double hi = std::min(ax.error_max, ax.estimate_max - value - 1e-9);
  return Uniform(rng, lo, hi);
}

// The seeded N(0, 1) jitter of grid node (i, j) of plane p.
double NodeJitter(uint64_t seed, int p, int i, int j) {
  auto mix = [](uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  };
  const uint64_t h = mix(seed * 1000003ULL + static_cast<uint64_t>((p * kGridNodes + i) * kGridNodes + j));
  const double u1 = (static_cast<double>(h >> 11) + 0.5) / 9007199254740992.0, u2 = (static_cast<double>(mix(h) >> 11) + 0.5) / 9007199254740992.0;
  return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// The jitter at (value, error), bilinear between grid nodes.
double Jitter(uint64_t seed, Parameter p, double value, double error) {
  const ParameterAxes& ax = AxesOf(p);
  const double x = std::clamp((value - ax.value_min) / (ax.value_max - ax.value_min), 0.0, 1.0) * (kGridNodes - 1);
  const double y = std::clamp((error - ax.error_min) / (ax.error_max - ax.error_min), 0.0, 1.0) * (kGridNodes - 1);
  const int i = std::min(kGridNodes - 2, static_cast<int>(x)), j = std::min(kGridNodes - 2, static_cast<int>(y));
  const double u = x - i, w = y - j;
  const int pi = ParameterIndex(p);
  return (1 - u) * ((1 - w) * NodeJitter(seed, pi, i, j) + w * NodeJitter(seed, pi, i, j + 1)) +
         u * ((1 - w) * NodeJitter(seed, pi, i + 1, j) + w * NodeJitter(seed, pi, i + 1, j + 1));
}

// The family's m in percent, without roughness.
double FamilyPercent(const TruthSurface& t, Parameter p, double value, double error) {
  const ParameterAxes& ax = AxesOf(p);
  if (t.family == TruthFamily::kMeasure) {
    const measure::Plane& plane = t.measure->plane(p);
    const auto& vn = plane.value_axis.nodes;
    const auto& en = plane.error_axis.nodes;
    const double v = std::clamp(value, vn.front(), vn.back()), e = std::clamp(error, en.front(), en.back());
    const double x = (*t.evaluator)(p, v, e);
    return std::isfinite(x) ? std::clamp(x, 50.0, 100.0) : 50.0;
  }
  const double tv = std::clamp(2 * (value - ax.value_min) / (ax.value_max - ax.value_min) - 1, -1.0, 1.0);
  // Through (-1, at_m1), (0, at_0), (1, at_1).
  auto quad = [tv](double at_m1, double at_0, double at_1) {
    return at_0 + 0.5 * (at_1 - at_m1) * tv + 0.5 * (at_1 + at_m1 - 2 * at_0) * tv * tv;
  };
  const double range = std::max(std::abs(ax.error_min), std::abs(ax.error_max));
  if (t.family == TruthFamily::kWeibull) {
    const auto& w = t.weibull[ParameterIndex(p)][error > 0 ? 1 : 0];
    const double plateau = quad(w[0], w[1], w[2]), a = range * quad(w[3], w[4], w[5]);
    return 100.0 * (0.5 + (plateau - 0.5) * (1 - std::exp(-std::pow(std::abs(error) / a, 3.0))));
  }
  if (t.family == TruthFamily::kPiecewise) {
    const auto& w = t.piecewise[ParameterIndex(p)][error > 0 ? 1 : 0];
    const double plateau = quad(w[0], w[1], w[2]), tolerance = std::max(0.0, range * quad(w[3], w[4], w[5])),
                 ramp = std::max(1e-6 * range, range * quad(w[6], w[7], w[8]));
    return 100.0 * (0.5 + (plateau - 0.5) * std::clamp((std::abs(error) - tolerance) / ramp, 0.0, 1.0));
  }
  const auto& [w0, b, c] = t.width[ParameterIndex(p)][error > 0 ? 1 : 0];
  const double u = 2 * (value - ax.value_min) / (ax.value_max - ax.value_min) - 1;  // not clamped: the edge widths continue
  const double w = w0 * range * std::exp(b * u + c * u * u);
  return 100.0 * std::min(1.0, 0.5 + std::abs(error) / (2 * w));
}

}  // namespace

std::vector<std::pair<std::string, TruthSurface>> ClosedLoopTruths(const std::string& planes_dir) {
  std::vector<std::pair<std::string, TruthSurface>> truths;
  if (std::filesystem::exists(std::filesystem::path(planes_dir) / "pitch_plane.json"))
    truths.push_back({"authors", TruthFromMeasure(measure::ImportReferencePlanes(planes_dir), 0.05)});
  TruthSurface weibull;
  weibull.family = TruthFamily::kWeibull;
  weibull.lapse = 0.05;
  truths.push_back({"Weibull", weibull});
  return truths;
}

TruthSurface TruthFromMeasure(const measure::Measure& m, double lapse) {
  TruthSurface t;
  t.family = TruthFamily::kMeasure;
  t.measure = std::make_shared<const measure::Measure>(m);
  t.evaluator = std::make_shared<const measure::MeasureEvaluator>(*t.measure);
  t.lapse = lapse;
  return t;
}

double TruthSurface::Percent(Parameter p, double value, double error) const {
  if (error == 0) return 50.0;
  double m = FamilyPercent(*this, p, value, error);
  if (family == TruthFamily::kMeasure) return m;
  const ParameterAxes& ax = AxesOf(p);
  const double fraction = (value - ax.value_min) / (ax.value_max - ax.value_min);
  for (const Dip& d : dips)
    if (d.parameter == ParameterIndex(p))
      m = 50 + (m - 50) * (1 - d.depth * std::max(0.0, 1 - std::abs(fraction - d.value) / d.half_width));
  if (roughness <= 0) return m;
  return std::clamp(m + roughness * Jitter(roughness_seed, p, value, error), 50.0, 100.0);
}

double TruthSurface::ChoiceProbability(const StimulusInfo& s, double sensitivity) const {
  double miss = 1.0;  // probability summation: noticed unless every parameter goes unnoticed
  for (Parameter p : measure::kAllParameters) {
    if (!s.Perturbs(p)) continue;
    const int i = ParameterIndex(p);
    const double m = Percent(p, s.gt_value[i], sensitivity * s.error[i]) / 100.0;
    miss *= 1 - (2 * m - 1);
  }
  return lapse / 2 + (1 - lapse) * (0.5 + 0.5 * (1 - miss));
}

namespace {
int AnswersFor(const SimulationOptions& o, const std::string& experiment) {
  const auto it = o.answers_per_experiment.find(experiment);
  return it == o.answers_per_experiment.end() ? o.answers_per_stimulus : it->second;
}
}  // namespace

std::vector<StimulusInfo> SimulateStimuli(const SimulationOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::vector<StimulusInfo> stimuli;
  char id[32];
  for (int i = 0; i < o.stimuli; ++i) {
    StimulusInfo s;
    std::snprintf(id, sizeof id, "sim-%06d", i);
    s.id = id;
    const double u = Uniform(rng, 0, 1);
    s.kind = u < o.sentinel_share ? common::StimulusKind::kSentinel : common::StimulusKind::kTrial;
    for (Parameter p : measure::kAllParameters) {
      const ParameterAxes& ax = AxesOf(p);
      s.gt_value[ParameterIndex(p)] = Uniform(rng, ax.value_min, ax.value_max);
      s.error[ParameterIndex(p)] = 0;
    }
    if (s.IsTrial()) {
      const bool multi = Uniform(rng, 0, 1) < o.multi_parameter_share;
      const int count = multi ? 2 + static_cast<int>(Uniform(rng, 0, 2)) : 1;
      std::array<int, 4> order = {0, 1, 2, 3};
      std::shuffle(order.begin(), order.end(), rng);
      for (int k = 0; k < count; ++k) {
        const int p = order[k];
        s.perturbed_mask |= static_cast<uint8_t>(1u << p);
        s.error[p] = DrawError(rng, AxesOf(measure::kAllParameters[p]), s.gt_value[p]);
      }
      s.experiment = multi ? "exp3" : (Uniform(rng, 0, 1) < 0.2 ? "exp2a" : "exp1");
    } else {
      s.experiment = "sentinel";
    }
    s.object = kObjects[static_cast<int>(Uniform(rng, 0, 3)) % 3];
    s.scene_type = kSceneTypes[static_cast<int>(Uniform(rng, 0, 2)) % 2];
    s.indoor = Uniform(rng, 0, 1) < 0.4 ? 1 : 0;
    s.object_height_fraction = Uniform(rng, 0.1, 0.5);
    s.mean_brightness = Uniform(rng, 0.2, 0.8);
    s.insertion_x = Uniform(rng, 20, 492);
    s.image_width = 512;
    s.panorama = "pano-" + std::to_string(i % 200) + ".exr";
    stimuli.push_back(std::move(s));
  }
  return stimuli;
}

SimulationOptions PaperScaleSimulation(const TruthSurface& truth, int scale, uint64_t seed) {
  SimulationOptions sim;
  sim.truth = truth;
  sim.seed = seed;
  sim.server_flags = false;               // an export from another platform: no verdict columns
  sim.rejected_participant_share = 0.10;  // random clickers, caught by the sentinel rules
  sim.flagged_answer_share = 0.02;        // too fast
  sim.multi_parameter_share = 0;          // unused with a given design: the design decides
  sim.answers_per_hit = 20;               // the server's HITs: 20 pairs, about 2 of them sentinels
  // Raw answers per image so that about 124.7k exp1 and 24 x 200 exp2 answers survive filtering.
  sim.answers_per_experiment = {{"exp1", 15 * scale}, {"exp2", 28 * scale}};
  return sim;
}

ResponseTable SimulateStudy(const SimulationOptions& o) { return SimulateAnswers(SimulateStimuli(o), o); }

ResponseTable SimulateAnswers(std::vector<StimulusInfo> stimuli, const SimulationOptions& o) {
  ResponseTable t;
  t.simulated = true;
  t.source = "simulation";
  t.server_flags = o.server_flags;
  if (!o.server_flags) t.attention_source = "none yet (the source has no server flags)";
  t.stimuli = std::move(stimuli);
  std::mt19937_64 rng(o.seed ^ 0x5eedULL);
  // Answer slots: every stimulus answers_per_stimulus times, shuffled, cut into HITs.
  std::vector<int32_t> slots;
  for (size_t s = 0; s < t.stimuli.size(); ++s)
    for (int k = 0, n = AnswersFor(o, t.stimuli[s].experiment); k < n; ++k) slots.push_back(static_cast<int32_t>(s));
  std::shuffle(slots.begin(), slots.end(), rng);
  int participant = -1, hits_left = 0;
  bool clicker = false;
  for (size_t start = 0; start < slots.size(); start += o.answers_per_hit) {
    if (hits_left == 0) {  // a new participant does 1 to 3 HITs
      ++participant;
      hits_left = 1 + static_cast<int>(Uniform(rng, 0, 3));
      clicker = Uniform(rng, 0, 1) < o.rejected_participant_share;
      t.participant_ids.push_back("p" + std::to_string(participant));
    }
    --hits_left;
    const int hit = static_cast<int>(t.hit_ids.size());
    t.hit_ids.push_back("h" + std::to_string(hit));
    const size_t end = std::min(slots.size(), start + o.answers_per_hit);
    for (size_t i = start; i < end; ++i) {
      AnswerRecord a;
      a.participant = participant, a.hit = hit, a.stimulus = slots[i];
      const StimulusInfo& s = t.stimuli[a.stimulus];
      const bool too_fast = Uniform(rng, 0, 1) < o.flagged_answer_share;
      a.participant_rejected = o.server_flags && clicker;
      a.flagged = o.server_flags && too_fast;
      double p = s.IsTrial() ? o.truth.ChoiceProbability(s, s.indoor == 1 ? o.indoor_sensitivity : 1.0) : 1 - o.truth.lapse / 2;
      if (clicker || too_fast) p = 0.5;
      a.chose_gt = Uniform(rng, 0, 1) < p;
      a.response_ms = static_cast<float>(too_fast ? 300.0 : 1500.0 + 4000.0 * Uniform(rng, 0, 1));
      a.answered_at_ms = 1.8e12 + 1000.0 * static_cast<double>(i);  // one answer a second, in slot order
      t.answers.push_back(a);
    }
  }
  return t;
}

}  // namespace percal::analysis
