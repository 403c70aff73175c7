#include "simulation/http_participants.h"

#include <httplib.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "common/hex_token.h"
#include "common/stimulus_manifest.h"
#include "measure/combination.h"
#include "measure/plane_evaluator.h"
#include "common/file_contents.h"

namespace percal::simulation {

using analysis::Parameter;
using analysis::ParameterIndex;
using analysis::StimulusInfo;

namespace {

struct ManifestEntry {
  StimulusInfo info;
  std::string gt_image;  // bytes of the ground-truth image
};

double Field(const nlohmann::json& j, const char* key) { return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0; }

std::unordered_map<std::string, ManifestEntry> ReadManifest(const std::string& dir) {
  std::unordered_map<std::string, ManifestEntry> out;
  for (const auto& entry : common::ReadStimulusManifest(common::ManifestPathOfSet(dir))) {
    const auto& j = entry.record;
    ManifestEntry e;
    StimulusInfo& s = e.info;
    s.id = entry.id;
    s.kind = common::ParseStimulusKind(j.value("kind", "trial"));
    const auto& gt = entry.Field("gt_camera");
    const auto deltas = j.value("deltas", nlohmann::json::object());
    s.gt_value = {Field(gt, "horizon_midpoint"), Field(gt, "roll_deg"), Field(gt, "hfov_deg"), Field(gt, "xi")};
    s.error = {Field(deltas, "horizon_midpoint"), Field(deltas, "roll_deg"), Field(deltas, "hfov_deg"), Field(deltas, "xi")};
    for (const auto& name : j.value("perturbed", nlohmann::json::array()))
      if (const auto p = measure::ParseParameter(name.get<std::string>())) s.perturbed_mask |= uint8_t(1u << ParameterIndex(*p));
    const auto& images = entry.Field("images");
    if (!images.contains("gt") || !images.at("gt").is_string()) throw std::invalid_argument(entry.where + ": needs field \"images.gt\"");
    e.gt_image = common::ReadFileContents(dir + "/" + images.at("gt").get<std::string>());
    out.emplace(s.id, std::move(e));
  }
  return out;
}

class Api {
 public:
  Api(const std::string& url, const std::string& admin_token, HttpParticipantsReport& report) : client_(url), report_(report) {
    if (!admin_token.empty()) client_.set_bearer_token_auth(admin_token.c_str());
    client_.set_connection_timeout(5);
    client_.set_read_timeout(30);
  }
  nlohmann::json Post(const std::string& path, const nlohmann::json& body) {
    for (int attempt = 0;; ++attempt) {
      auto res = client_.Post(path, body.dump(), "application/json");
      if (!res) throw std::runtime_error("POST " + path + ": " + httplib::to_string(res.error()));
      if (res->status == 429 && attempt < 200) {
        ++report_.retries;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      if (res->status != 200) throw std::runtime_error("POST " + path + ": HTTP " + std::to_string(res->status) + ": " + res->body);
      return nlohmann::json::parse(res->body);
    }
  }
  std::string Get(const std::string& path) {
    for (int attempt = 0;; ++attempt) {
      auto res = client_.Get(path);
      if (!res) throw std::runtime_error("GET " + path + ": " + httplib::to_string(res.error()));
      if (res->status == 429 && attempt < 200) {
        ++report_.retries;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      if (res->status != 200) throw std::runtime_error("GET " + path + ": HTTP " + std::to_string(res->status));
      return res->body;
    }
  }

 private:
  httplib::Client client_;
  HttpParticipantsReport& report_;
};

}  // namespace

HttpParticipantsReport RunHttpParticipants(const HttpParticipantsOptions& o) {
  const auto manifest = ReadManifest(o.stimulus_set);
  std::optional<measure::MeasureEvaluator> measure;
  if (!o.measure_path.empty()) measure.emplace(measure::LoadMeasure(o.measure_path));
  HttpParticipantsReport report;
  Api api(o.url, o.admin_token, report);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0, 1);

  auto probability = [&](const StimulusInfo& s) {
    if (!s.IsTrial()) return 0.97;
    if (!measure) return o.truth.ChoiceProbability(s);
    std::vector<double> percents;
    for (Parameter p : measure::kAllParameters)
      if (s.Perturbs(p)) percents.push_back((*measure)(p, s.gt_value[ParameterIndex(p)], s.error[ParameterIndex(p)]));
    const double combined = measure::CombinePercent(percents);
    if (!std::isfinite(combined)) {
      ++report.undefined_truth;
      return 0.5;
    }
    return o.truth.lapse / 2 + (1 - o.truth.lapse) * combined / 100;
  };

  for (int i = 0; i < o.participants; ++i) {
    const std::string who = o.id_prefix + "-" + std::to_string(o.seed) + "-" + std::to_string(i);
    const bool clicker = u(rng) < o.random_clicker_share;
    // The participant's resume secret (a page makes its own the same way), seeded like the rest.
    const std::string secret = common::HexToken(32, [&] { return static_cast<unsigned>(u(rng) * 16); });
    ++report.participants;
    for (int h = 0; h < o.hits_per_participant; ++h) {
      const auto session = api.Post("/api/session", {{"recruitment", "lab"}, {"participant", who}, {"secret", secret}});
      if (session.value("status", "") != "active") break;  // done, rejected or targets met
      const auto& hit = session.at("hit");
      const std::string hit_id = hit.at("hit_id").get<std::string>();
      ++report.hits;
      const int start = hit.value("next_position", 0);
      for (const auto& item : hit.at("items")) {
        const int position = item.at("position").get<int>();
        if (position < start) continue;
        const std::string stimulus = item.at("stimulus_id").get<std::string>();
        const auto it = manifest.find(stimulus);
        if (it == manifest.end()) throw std::runtime_error("the server assigned " + stimulus + ", which is not in " + o.stimulus_set);
        const std::string left = api.Get(item.at("left").get<std::string>());
        api.Get(item.at("right").get<std::string>());  // a participant loads both
        const bool gt_left = left == it->second.gt_image;
        const bool choose_gt = clicker ? u(rng) < 0.5 : u(rng) < probability(it->second.info);
        const std::string side = (choose_gt == gt_left) ? "left" : "right";
        api.Post("/api/answer", {{"client_answer_id", who + "-" + hit_id.substr(0, 8) + "-" + std::to_string(position)},
                                 {"hit_id", hit_id},
                                 {"position", position},
                                 {"stimulus_id", stimulus},
                                 {"chosen_side", side},
                                 {"response_ms", 1200.0 + 3000.0 * u(rng)},
                                 {"secret", secret}});
        ++report.answers;
        report.choices.emplace_back(stimulus, choose_gt);
      }
    }
  }
  return report;
}

}  // namespace percal::simulation
