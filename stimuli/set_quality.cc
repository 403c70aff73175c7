#include "stimuli/set_quality.h"

#include <algorithm>
#include <cstdio>

namespace percal::stimuli {

namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t i = size_t(pos);
  return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v.back();
}

}  // namespace

SetQuality SummarizeSetQuality(const std::vector<nlohmann::json>& manifest, const QualityThresholds& t) {
  SetQuality s;
  std::vector<double> clipped, background, noise, speckle;
  int shading_ok = 0;
  for (const auto& record : manifest) {
    const std::string id = record.value("id", "?");
    for (const char* image : {"gt", "perturbed"}) {
      StimulusProblem problem{id, image, {}};
      try {
        const QualityFigures q = QualityFigures::FromJson(record.at("quality").at(image));
        ++s.images;
        clipped.push_back(q.object_clipped), background.push_back(q.background_clipped);
        noise.push_back(q.noise_rms), speckle.push_back(q.speckle);
        shading_ok += q.shading_range >= t.min_shading_range;
        s.cut_by_frame += q.object_at_edge > t.max_object_at_edge;
        problem.reasons = QualityProblems(q, t);
      } catch (const nlohmann::json::exception&) {
        problem.reasons = {"no quality figures (re-render the set)"};
      }
      if (!problem.reasons.empty()) s.problems.push_back(problem);
    }
  }
  s.object_clipped_median = Quantile(clipped, 0.5), s.object_clipped_p95 = Quantile(clipped, 0.95);
  s.shading_ok_share = s.images ? double(shading_ok) / s.images : 0;
  s.background_clipped_median = Quantile(background, 0.5);
  s.noise_rms_median = Quantile(noise, 0.5), s.noise_rms_p95 = Quantile(noise, 0.95);
  s.speckle_median = Quantile(speckle, 0.5), s.speckle_max = speckle.empty() ? 0 : *std::max_element(speckle.begin(), speckle.end());
  return s;
}

std::string FormatSetQuality(const SetQuality& q, int max_problems) {
  char buf[768];
  std::string out;
  std::snprintf(buf, sizeof buf,
                "quality of %d images:\n"
                "  object clipped      median %.2f %%, 95th percentile %.2f %%   (targets <= 1 %%, <= 5 %%)\n"
                "  shading range       >= 0.15 in %.1f %% of images              (target >= 95 %%)\n"
                "  background clipped  median %.2f %%\n"
                "  noise on object+shadow  median %.2f, 95th percentile %.2f levels RMS; speckle median %.3f %%, max %.3f %%\n"
                "  cut by the frame    %d images\n",
                q.images, 100 * q.object_clipped_median, 100 * q.object_clipped_p95, 100 * q.shading_ok_share,
                100 * q.background_clipped_median, q.noise_rms_median, q.noise_rms_p95, 100 * q.speckle_median, 100 * q.speckle_max, q.cut_by_frame);
  out += buf;
  int shown = 0;
  for (const auto& p : q.problems) {
    if (shown++ == max_problems) {
      out += "  ... and " + std::to_string(q.problems.size() - max_problems) + " more\n";
      break;
    }
    out += "  warning: " + p.pair_id + " " + p.image + ":";
    for (size_t i = 0; i < p.reasons.size(); ++i) out += (i ? "; " : " ") + p.reasons[i];
    out += "\n";
  }
  return out;
}

}  // namespace percal::stimuli
