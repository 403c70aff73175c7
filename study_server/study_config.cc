#include "study_server/study_config.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include "study_server/client_address.h"
#include "study_server/submit_url.h"

namespace percal::study_server {

nlohmann::json DefaultTexts() {
  return {
      {"title", "Which image looks most natural?"},
      {"consent",
       {"This study is part of research on how people perceive camera geometry in images. It takes about 5 minutes.",
        "We record your choices, your response times and your platform identifier; nothing else. You may stop at any time.",
        "By pressing Start you agree to take part."}},
      {"instructions",
       {"You will see pairs of images side by side. Each contains the same virtual object inserted into a photograph.",
        "Ignore colour, texture, shadows and lighting: judge only whether the object's orientation is coherent with the background.",
        "Answer with the mouse, or with the keys F / left arrow (left image) and J / right arrow (right image)."}},
      {"question", "Select the image where the orientation of the virtual object looks most natural to you"},
      {"start_button", "Start"},
      {"loading", "Loading images..."},
      {"image_error", "An image could not be loaded. Please check your connection and reload the page; your progress is kept."},
      {"end_message", "Thank you! Your answers are saved."},
      {"code_label", "Your completion code:"},
      {"preview_message", "Preview: accept the HIT to start the study."},
      {"already_done_message", "You have already taken part in this study. Thank you!"},
      {"targets_met_message", "The study has collected all the answers it needs. Thank you for your interest!"},
      {"rejected_message", "Your answers did not pass the attention checks."},
      {"failed_checks_message", "Some attention checks failed; you will be redirected with a different code."},
      {"mobile_message", "This study needs a desktop or laptop computer with a keyboard or mouse."},
      {"small_window_message", "Please enlarge your browser window to at least {w} x {h} pixels."},
      {"saving", "Saving your answers..."},
      {"offline", "Connection problem: retrying. Please keep this page open."}};
}

namespace {

const nlohmann::json& Section(const nlohmann::json& j, const char* name) {
  static const nlohmann::json empty = nlohmann::json::object();
  if (!j.contains(name)) return empty;
  if (!j.at(name).is_object()) throw std::invalid_argument(std::string("config: ") + name + " must be an object");
  return j.at(name);
}

void RejectUnknown(const nlohmann::json& obj, const std::string& section, const std::vector<std::string>& known) {
  for (const auto& [k, v] : obj.items())
    if (std::find(known.begin(), known.end(), k) == known.end())
      throw std::invalid_argument("config: unknown key " + section + (section.empty() ? "" : ".") + k);
}

// Reads the keys of one section: Field(key, out) for each, then Done() refuses any key
// that was not read.
class SectionReader {
 public:
  SectionReader(const nlohmann::json& j, const char* name) : obj_(Section(j, name)), name_(name) {}

  template <typename T>
  SectionReader& Field(const char* key, T& out) {
    known_.push_back(key);
    if (!obj_.contains(key)) return *this;
    try {
      out = obj_.at(key).get<T>();
    } catch (const nlohmann::json::exception&) {
      throw std::invalid_argument("config: " + name_ + "." + key + " has the wrong type");
    }
    return *this;
  }
  void Done() const { RejectUnknown(obj_, name_, known_); }

 private:
  const nlohmann::json& obj_;
  std::string name_;
  std::vector<std::string> known_;
};

}  // namespace

StudyConfig StudyConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("config: the top level must be a JSON object");
  RejectUnknown(j, "", {"hit", "checks", "client", "recruitment", "server", "texts", "$comment"});
  StudyConfig c;
  SectionReader(j, "hit")
      .Field("pairs_per_hit", c.pairs_per_hit)
      .Field("sentinels_per_hit", c.sentinels_per_hit)
      .Field("target_answers_per_stimulus", c.target_answers_per_stimulus)
      .Field("hit_timeout_minutes", c.hit_timeout_minutes)
      .Field("reservation_minutes", c.reservation_minutes)
      .Field("max_hits_per_participant", c.max_hits_per_participant)
      .Field("seed", c.seed)
      .Done();
  SectionReader(j, "checks")
      .Field("failed_sentinel_flags_hit", c.failed_sentinel_flags_hit)
      .Field("min_response_ms", c.min_response_ms)
      .Field("sentinel_accuracy_threshold", c.sentinel_accuracy_threshold)
      .Field("min_sentinels_for_rejection", c.min_sentinels_for_rejection)
      .Field("burst_window_seconds", c.burst_window_seconds)
      .Done();
  SectionReader(j, "client")
      .Field("min_window_width", c.min_window_width)
      .Field("min_window_height", c.min_window_height)
      .Field("block_mobile", c.block_mobile)
      .Field("retry_initial_ms", c.retry_initial_ms)
      .Field("retry_max_ms", c.retry_max_ms)
      .Field("max_image_scale", c.max_image_scale)
      .Done();
  SectionReader(j, "recruitment")
      .Field("prolific_completion_url", c.prolific_completion_url)
      .Field("prolific_completion_code", c.prolific_completion_code)
      .Field("prolific_failed_code", c.prolific_failed_code)
      .Field("mturk_submit_origins", c.mturk_submit_origins)
      .Field("mturk_submit_prefixes", c.mturk_submit_origins)
      .Done();
  std::string mode = "group";
  SectionReader(j, "server")
      .Field("commit_mode", mode)
      .Field("threads", c.threads)
      .Field("max_body_bytes", c.max_body_bytes)
      .Field("max_connections_per_address", c.max_connections_per_address)
      .Field("request_timeout_seconds", c.request_timeout_seconds)
      .Field("keep_alive_seconds", c.keep_alive_seconds)
      .Field("keep_alive_requests", c.keep_alive_requests)
      .Field("trusted_proxies", c.trusted_proxies)
      .Field("new_sessions_ip_per_minute", c.new_sessions_ip_per_minute)
      .Field("new_sessions_ip_burst", c.new_sessions_ip_burst)
      .Field("rate_ip_per_second", c.rate_ip_per_second)
      .Field("rate_ip_burst", c.rate_ip_burst)
      .Field("rate_participant_per_second", c.rate_participant_per_second)
      .Field("rate_participant_burst", c.rate_participant_burst)
      .Done();
  if (mode == "group") c.commit_mode = CommitMode::kGroup;
  else if (mode == "per_answer") c.commit_mode = CommitMode::kPerAnswer;
  else throw std::invalid_argument("config: server.commit_mode must be \"group\" or \"per_answer\"");
  c.texts = DefaultTexts();
  if (j.contains("texts")) {
    const auto& t = Section(j, "texts");
    for (const auto& [k, v] : t.items()) {
      if (!c.texts.contains(k)) throw std::invalid_argument("config: unknown key texts." + k);
      if (!(v.is_string() || (v.is_array() && std::all_of(v.begin(), v.end(), [](const auto& e) { return e.is_string(); }))))
        throw std::invalid_argument("config: texts." + k + " must be a string or an array of strings");
      c.texts[k] = v;
    }
  }
  if (const auto why = c.Check(); !why.empty()) throw std::invalid_argument("config: " + why);
  return c;
}

StudyConfig StudyConfig::FromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read config file '" + path + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument("config file '" + path + "' is not valid JSON: " + e.what());
  }
  return FromJson(j);
}

std::string StudyConfig::Check() const {
  if (pairs_per_hit < 1 || pairs_per_hit > 500) return "hit.pairs_per_hit must be in [1, 500]";
  if (sentinels_per_hit < 0 || sentinels_per_hit >= pairs_per_hit) return "hit.sentinels_per_hit must be in [0, pairs_per_hit)";
  if (target_answers_per_stimulus < 1) return "hit.target_answers_per_stimulus must be >= 1";
  if (hit_timeout_minutes < 1) return "hit.hit_timeout_minutes must be >= 1";
  if (reservation_minutes < 1) return "hit.reservation_minutes must be >= 1";
  if (max_hits_per_participant < 1) return "hit.max_hits_per_participant must be >= 1";
  if (min_response_ms < 0) return "checks.min_response_ms must be >= 0";
  if (sentinel_accuracy_threshold < 0 || sentinel_accuracy_threshold > 1) return "checks.sentinel_accuracy_threshold must be in [0, 1]";
  if (min_sentinels_for_rejection < 1) return "checks.min_sentinels_for_rejection must be >= 1";
  if (burst_window_seconds < 0) return "checks.burst_window_seconds must be >= 0";
  if (retry_initial_ms < 10 || retry_max_ms < retry_initial_ms) return "client.retry_initial_ms must be >= 10 and <= client.retry_max_ms";
  if (threads < 1 || threads > 4096) return "server.threads must be in [1, 4096]";
  if (max_body_bytes < 256) return "server.max_body_bytes must be >= 256";
  if (max_connections_per_address < 0) return "server.max_connections_per_address must be >= 0 (0: no limit)";
  if (request_timeout_seconds < 1 || request_timeout_seconds > 600) return "server.request_timeout_seconds must be in [1, 600]";
  if (keep_alive_seconds < 1 || keep_alive_seconds > 600) return "server.keep_alive_seconds must be in [1, 600]";
  if (keep_alive_requests < 1) return "server.keep_alive_requests must be >= 1";
  if (new_sessions_ip_per_minute < 0 || new_sessions_ip_burst < 0) return "server.new_sessions_ip_* must be >= 0 (0 per minute disables)";
  for (const auto& a : trusted_proxies)
    if (!IsIpAddress(a)) return "server.trusted_proxies: '" + a + "' is not a numeric IP address";
  if (rate_ip_per_second < 0 || rate_participant_per_second < 0 || rate_ip_burst < 0 || rate_participant_burst < 0)
    return "server.rate_* must be >= 0 (0 disables)";
  if (!(max_image_scale >= 1 && max_image_scale <= 4)) return "client.max_image_scale must be in [1, 4]";
  for (const auto& o : mturk_submit_origins)
    if (const auto why = CheckSubmitOrigin(o); !why.empty()) return "recruitment.mturk_submit_origins: " + why;
  return "";
}

nlohmann::json StudyConfig::PublicJson() const {
  return {{"texts", texts},
          {"min_window_width", min_window_width},
          {"min_window_height", min_window_height},
          {"block_mobile", block_mobile},
          {"retry_initial_ms", retry_initial_ms},
          {"retry_max_ms", retry_max_ms},
          {"max_image_scale", max_image_scale},
          {"pairs_per_hit", pairs_per_hit}};
}

}  // namespace percal::study_server
