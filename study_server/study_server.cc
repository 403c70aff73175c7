#include "study_server/study_server.h"

#include <fstream>
#include <sstream>

#include "common/hex_token.h"
#include "common/resource_dir.h"
#include "study_server/answers_export.h"

namespace percal::study_server {

std::filesystem::path DefaultWebDir() { return common::ResourcePath("study_server/web"); }

void ReplyJson(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json");
}

namespace {

void ReplyError(httplib::Response& res, int status, const std::string& message) { ReplyJson(res, status, {{"error", message}}); }

std::string ContentType(const std::filesystem::path& p) {
  const auto ext = p.extension().string();
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".webp") return "image/webp";
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  return "application/octet-stream";
}

nlohmann::json ParseBody(const httplib::Request& req) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(req.body);
  } catch (const nlohmann::json::parse_error& e) {
    throw ApiError(400, std::string("malformed JSON body: ") + e.what());
  }
  if (!j.is_object()) throw ApiError(400, "the request body must be a JSON object");
  return j;
}

std::string GetString(const nlohmann::json& j, const char* key, bool required, size_t max_len = 64) {
  if (!j.contains(key) || j.at(key).is_null()) {
    if (required) throw ApiError(400, std::string("missing field '") + key + "'");
    return "";
  }
  if (!j.at(key).is_string()) throw ApiError(400, std::string("field '") + key + "' must be a string");
  auto s = j.at(key).get<std::string>();
  if (s.size() > max_len) throw ApiError(400, std::string("field '") + key + "' is longer than " + std::to_string(max_len) + " characters");
  return s;
}

std::string GetId(const nlohmann::json& j, const char* key, bool required) {
  auto s = GetString(j, key, required);
  if (!s.empty() && !IsValidId(s)) throw ApiError(400, std::string("field '") + key + "' is not a valid id (1-64 of A-Z a-z 0-9 . _ -)");
  if (required && s.empty()) throw ApiError(400, std::string("field '") + key + "' must not be empty");
  return s;
}

bool IsHitId(const std::string& s) {
  return common::IsHexToken(s, 32);
}

bool ConstantTimeEquals(const std::string& a, const std::string& b) {
  unsigned diff = a.size() != b.size();
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

bool AllowedSubmitTarget(const std::string& url, const std::vector<std::string>& prefixes) {
  for (const auto& p : prefixes)
    if (url.rfind(p, 0) == 0 && (url.size() == p.size() || p.back() == '/' || p.back() == ':' || url[p.size()] == '/' || url[p.size()] == ':'))
      return url.find_first_of("\"'<> \\") == std::string::npos;
  return false;
}

ParticipantInfo ParticipantFromJson(const nlohmann::json& j, const StudyConfig& config, const httplib::Request& req) {
  ParticipantInfo p;
  p.recruitment = GetString(j, "recruitment", true);
  p.user_agent = req.get_header_value("User-Agent");
  if (p.recruitment == "mturk") {
    p.assignment_id = GetString(j, "assignment_id", true);
    if (p.assignment_id == "ASSIGNMENT_ID_NOT_AVAILABLE") throw ApiError(400, "MTurk preview: accept the HIT before starting");
    if (!IsValidId(p.assignment_id)) throw ApiError(400, "field 'assignment_id' is not a valid id");
    p.external_id = GetId(j, "worker_id", true);
    p.mturk_hit_id = GetId(j, "hit_id", false);
    p.turk_submit_to = GetString(j, "turk_submit_to", true, 200);
    if (!AllowedSubmitTarget(p.turk_submit_to, config.mturk_submit_prefixes))
      throw ApiError(400, "turkSubmitTo '" + p.turk_submit_to + "' is not an allowed MTurk submit host");
  } else if (p.recruitment == "prolific") {
    p.external_id = GetId(j, "prolific_pid", true);
    p.study_id = GetId(j, "study_id", false);
    p.session_id = GetId(j, "session_id", false);
  } else if (p.recruitment == "lab") {
    p.external_id = GetId(j, "participant", true);
  } else {
    throw ApiError(400, "field 'recruitment' must be mturk, prolific or lab");
  }
  return p;
}

AnswerRequest AnswerFromJson(const nlohmann::json& j) {
  AnswerRequest a;
  a.client_answer_id = GetId(j, "client_answer_id", true);
  if (a.client_answer_id.size() < 8) throw ApiError(400, "field 'client_answer_id' must have at least 8 characters");
  a.hit_id = GetString(j, "hit_id", true);
  if (!IsHitId(a.hit_id)) throw ApiError(400, "field 'hit_id' is not a HIT id (32 hex digits)");
  if (!j.contains("position") || !j.at("position").is_number_integer()) throw ApiError(400, "field 'position' must be an integer");
  const auto pos = j.at("position").get<int64_t>();
  if (pos < 0 || pos > 100000) throw ApiError(400, "field 'position' is out of range");
  a.position = static_cast<int>(pos);
  a.stimulus_id = GetId(j, "stimulus_id", true);
  a.chosen_side = GetString(j, "chosen_side", true);
  if (a.chosen_side != "left" && a.chosen_side != "right") throw ApiError(400, "field 'chosen_side' must be left or right");
  if (!j.contains("response_ms") || !j.at("response_ms").is_number()) throw ApiError(400, "field 'response_ms' must be a number");
  a.response_ms = j.at("response_ms").get<double>();
  if (!(a.response_ms >= 0 && a.response_ms <= 3.6e6)) throw ApiError(400, "field 'response_ms' must be in [0, 3600000]");
  return a;
}

}  // namespace

void ReplyFile(httplib::Response& res, const std::filesystem::path& root, const std::string& relative, bool cacheable) {
  std::error_code ec;
  const auto base = std::filesystem::weakly_canonical(root, ec);
  const auto full = std::filesystem::weakly_canonical(root / relative, ec);
  const auto rel = full.lexically_relative(base);
  if (ec || rel.empty() || *rel.begin() == ".." || !std::filesystem::is_regular_file(full)) {
    ReplyError(res, 404, "file not found");
    return;
  }
  std::ifstream in(full, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  res.status = 200;
  res.set_header("Cache-Control", cacheable ? "private, max-age=3600" : "no-cache");
  res.set_content(data.str(), ContentType(full).c_str());
}

StudyServer::StudyServer(StudyStore& store, const StimulusSet& set, ServerOptions options)
    : store_(store),
      set_root_(set.root),
      options_(std::move(options)),
      committer_(store, store.config().commit_mode),
      per_ip_(store.config().rate_ip_per_second, store.config().rate_ip_burst),
      per_participant_(store.config().rate_participant_per_second, store.config().rate_participant_burst) {
  if (options_.admin_token.size() < 8) throw std::invalid_argument("the admin token must have at least 8 characters");
  if (!std::filesystem::is_regular_file(options_.web_dir / "index.html"))
    throw std::invalid_argument("web client not found: " + (options_.web_dir / "index.html").string() + " (use --web-dir)");
  const int threads = store.config().threads;
  http_.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  http_.set_payload_max_length(static_cast<size_t>(store.config().max_body_bytes));
  // cpp-httplib (Debian's build) listens with a backlog of 5, which drops SYNs when hundreds
  // of participants connect at once; remember the socket and raise the backlog after bind.
  http_.set_socket_options([this](socket_t sock) {
    httplib::default_socket_options(sock);
    listen_socket_ = sock;
  });
  http_.set_tcp_nodelay(true);  // small JSON replies: no Nagle delay
  http_.set_keep_alive_max_count(1000);
  http_.set_keep_alive_timeout(2);
  Routes();
}

StudyServer::~StudyServer() { Stop(); }

int StudyServer::Bind(const std::string& host, int port) {
  int bound = port;
  if (port == 0) {
    bound = http_.bind_to_any_port(host);
    if (bound <= 0) throw std::runtime_error("cannot bind " + host);
  } else if (!http_.bind_to_port(host, port)) {
    throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port));
  }
  if (listen_socket_ >= 0) ::listen(listen_socket_, 1024);  // Linux: a second listen() resizes the queue
  return bound;
}

bool StudyServer::Run() { return http_.listen_after_bind(); }
void StudyServer::Stop() { http_.Stop(); }

bool StudyServer::AdminAllowed(const httplib::Request& req, httplib::Response& res) const {
  std::string token = req.get_param_value("token");
  const auto auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0) token = auth.substr(7);
  if (token.empty()) {
    ReplyError(res, 401, "admin token required (Authorization: Bearer <token> or ?token=)");
    return false;
  }
  if (!ConstantTimeEquals(token, options_.admin_token)) {
    ReplyError(res, 403, "wrong admin token");
    return false;
  }
  return true;
}

void StudyServer::Routes() {
  using httplib::Request;
  using httplib::Response;
  using HR = httplib::Server::HandlerResponse;

  http_.set_exception_handler([](const Request&, Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const ApiError& e) {
      ReplyError(res, e.status, e.what());
    } catch (const std::exception& e) {
      ReplyError(res, 500, std::string("internal error: ") + e.what());
    } catch (...) {
      ReplyError(res, 500, "internal error");
    }
  });
  http_.set_error_handler(httplib::Server::HandlerWithResponse([](const Request& req, Response& res) {
    if (!res.body.empty()) return HR::Unhandled;
    if (res.status == 404) ReplyError(res, 404, "no such route: " + req.method + " " + req.path);
    else if (res.status == 413) ReplyError(res, 413, "request body too large");
    else if (res.status == 400) ReplyError(res, 400, "malformed request");
    else ReplyError(res, res.status, "request failed");
    return HR::Handled;
  }));
  // Per-IP limit on state-changing requests.
  http_.set_pre_routing_handler([this](const Request& req, Response& res) {
    if (req.method == "POST" && !per_ip_.Allow(req.remote_addr)) {
      ReplyError(res, 429, "too many requests from this address; slow down and retry");
      return HR::Handled;
    }
    return HR::Unhandled;
  });

  const auto web = options_.web_dir;
  if (!http_.set_mount_point("/static", web.string())) throw std::invalid_argument("cannot serve " + web.string());
  http_.Get("/", [web](const Request&, Response& res) { ReplyFile(res, web, "index.html", false); });
  http_.Get("/admin", [web](const Request&, Response& res) { ReplyFile(res, web, "admin.html", false); });
  http_.Get("/admin/gallery", [web](const Request&, Response& res) { ReplyFile(res, web, "gallery.html", false); });
  http_.Get("/healthz", [](const Request&, Response& res) { ReplyJson(res, 200, {{"ok", true}}); });

  http_.Get("/api/config", [this](const Request&, Response& res) { ReplyJson(res, 200, store_.config().PublicJson()); });

  http_.Post("/api/session", [this](const Request& req, Response& res) {
    const auto who = ParticipantFromJson(ParseBody(req), store_.config(), req);
    if (!per_participant_.Allow(who.recruitment + ":" + who.external_id))
      return ReplyError(res, 429, "too many requests for this participant; slow down and retry");
    const auto outcome = committer_.Start(who);
    ReplyJson(res, outcome.status, outcome.body);
  });

  http_.Post("/api/answer", [this](const Request& req, Response& res) {
    const auto answer = AnswerFromJson(ParseBody(req));
    if (!per_participant_.Allow("hit:" + answer.hit_id))
      return ReplyError(res, 429, "too many answers for this HIT; slow down and retry");
    const auto outcome = committer_.Submit(answer);
    ReplyJson(res, outcome.status, outcome.body);
  });

  http_.Post("/api/feedback", [this](const Request& req, Response& res) {
    const auto j = ParseBody(req);
    const auto hit = GetString(j, "hit_id", true);
    if (!IsHitId(hit)) throw ApiError(400, "field 'hit_id' is not a HIT id (32 hex digits)");
    store_.SaveFeedback(hit, GetString(j, "text", true, 2000));
    ReplyJson(res, 200, {{"ok", true}});
  });

  http_.Get(R"(/api/image/([0-9a-f]{32})/([0-9]{1,5})/(left|right))", [this](const Request& req, Response& res) {
    const auto rel = store_.ImageForItem(req.matches[1], std::stoi(req.matches[2]), req.matches[3]);
    ReplyFile(res, set_root_, rel, true);
  });
  http_.Get(R"(/api/image/.*)", [](const Request&, Response& res) {
    ReplyError(res, 400, "image URLs are /api/image/<hit id: 32 hex>/<position>/<left|right>");
  });

  http_.Get("/admin/api/summary", [this](const Request& req, Response& res) {
    if (AdminAllowed(req, res)) ReplyJson(res, 200, store_.AdminSummary());
  });
  http_.Get("/admin/api/stimuli", [this](const Request& req, Response& res) {
    if (AdminAllowed(req, res)) ReplyJson(res, 200, store_.StimuliForGallery());
  });
  http_.Get(R"(/admin/api/image/([A-Za-z0-9_-][A-Za-z0-9._-]{0,63})/(gt|perturbed))", [this](const Request& req, Response& res) {
    if (AdminAllowed(req, res)) ReplyFile(res, set_root_, store_.ImageForStimulus(req.matches[1], req.matches[2]), true);
  });
  http_.Get("/admin/api/export", [this](const Request& req, Response& res) {
    if (!AdminAllowed(req, res)) return;
    const std::string name = req.has_param("format") ? req.get_param_value("format") : "csv";
    ExportFormat format;
    try {
      format = ParseExportFormat(name);
    } catch (const std::invalid_argument& e) {
      return ReplyError(res, 400, e.what());
    }
    std::ostringstream out;
    store_.WithDatabase([&](Database& db) { ExportAnswers(db, format, out); });
    res.set_header("Content-Disposition", format == ExportFormat::kCsv ? "attachment; filename=answers.csv" : "attachment; filename=answers.json");
    res.set_content(out.str(), format == ExportFormat::kCsv ? "text/csv" : "application/json");
  });
}

}  // namespace percal::study_server
