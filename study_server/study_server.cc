#include "study_server/study_server.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/hex_token.h"
#include "common/resource_dir.h"
#include "study_server/answers_export.h"
#include "study_server/client_address.h"
#include "study_server/constant_time_equal.h"
#include "study_server/submit_url.h"
#include "study_server/utf8_text.h"
#include "common/file_contents.h"

namespace percal::study_server {

std::filesystem::path DefaultWebDir() { return common::ResourcePath("study_server/web"); }

void ReplyJson(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  // Replace mode: a reply never throws on text that is not valid UTF-8 (e.g. rows stored by
  // an older percal); nothing a client sent is echoed raw anyway.
  res.set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/json");
}

namespace {

void ReplyError(httplib::Response& res, int status, const std::string& message) { ReplyJson(res, status, {{"error", message}}); }

int64_t SteadyNowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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

// The parser's messages quote the input, so they are not passed on: only where it failed.
nlohmann::json ParseBody(const std::string& body) {
  if (body.find('\0') != std::string::npos) throw ApiError(400, "malformed JSON body: it contains a NUL byte");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(body);
  } catch (const nlohmann::json::parse_error& e) {
    throw ApiError(400, "malformed JSON body (syntax error or invalid UTF-8 near byte " + std::to_string(e.byte) + ")");
  } catch (const nlohmann::json::exception&) {
    throw ApiError(400, "malformed JSON body: a number is out of range");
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

// The resume secret, if the body has one: 32 hex digits.
std::string GetSecret(const nlohmann::json& j) {
  const auto s = GetString(j, "secret", false);
  if (!s.empty() && !IsHitId(s)) throw ApiError(400, "field 'secret' is not a session secret (32 hex digits)");
  return s;
}

ParticipantInfo ParticipantFromJson(const nlohmann::json& j, const StudyConfig& config, const httplib::Request& req) {
  ParticipantInfo p;
  p.recruitment = GetString(j, "recruitment", true);
  p.secret = GetSecret(j);
  p.user_agent = SafeUtf8(req.get_header_value("User-Agent"), 300);
  if (p.recruitment == "mturk") {
    p.assignment_id = GetString(j, "assignment_id", true);
    if (p.assignment_id == "ASSIGNMENT_ID_NOT_AVAILABLE") throw ApiError(400, "MTurk preview: accept the HIT before starting");
    if (!IsValidId(p.assignment_id)) throw ApiError(400, "field 'assignment_id' is not a valid id");
    p.external_id = GetId(j, "worker_id", true);
    p.mturk_hit_id = GetId(j, "hit_id", false);
    p.turk_submit_to = GetString(j, "turk_submit_to", true, 200);
    if (!AllowedSubmitUrl(p.turk_submit_to, config.mturk_submit_origins))
      throw ApiError(400, "turkSubmitTo is not an allowed MTurk submit host (https, no user info, a host of recruitment.mturk_submit_origins)");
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
  a.secret = GetSecret(j);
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
  res.status = 200;
  res.set_header("Cache-Control", cacheable ? "private, max-age=3600" : "no-cache");
  res.set_content(common::ReadFileContents(full), ContentType(full).c_str());
}

StudyServer::StudyServer(StudyStore& store, const StimulusSet& set, ServerOptions options)
    : store_(store),
      set_root_(set.root),
      options_(std::move(options)),
      committer_(store, store.config().commit_mode),
      per_ip_(store.config().rate_ip_per_second, store.config().rate_ip_burst),
      per_participant_(store.config().rate_participant_per_second, store.config().rate_participant_burst),
      new_sessions_per_ip_(store.config().new_sessions_ip_per_minute / 60.0, store.config().new_sessions_ip_burst),
      clock_(int64_t{store.config().hit_timeout_minutes} * 60000) {
  if (options_.admin_token.size() < 8) throw std::invalid_argument("the admin token must have at least 8 characters");
  if (!std::filesystem::is_regular_file(options_.web_dir / "index.html"))
    throw std::invalid_argument("web client not found: " + (options_.web_dir / "index.html").string() + " (use --web-dir)");
  const auto& config = store.config();
  http_.set_thread_count(static_cast<size_t>(config.threads));
  http_.set_payload_max_length(static_cast<size_t>(config.max_body_bytes));  // covers Content-Length only; see PostJson
  http_.set_connection_limits({config.max_connections_per_address, config.request_timeout_seconds * 1000, config.trusted_proxies});
  // cpp-httplib (Debian's build) listens with a backlog of 5, which drops SYNs when hundreds
  // of participants connect at once; remember the socket and raise the backlog after bind.
  http_.set_socket_options([this](socket_t sock) {
    httplib::default_socket_options(sock);
    listen_socket_ = sock;
  });
  http_.set_tcp_nodelay(true);  // small JSON replies: no Nagle delay
  http_.set_keep_alive_max_count(static_cast<size_t>(config.keep_alive_requests));
  http_.set_keep_alive_timeout(config.keep_alive_seconds);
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

bool StudyServer::Trusted(const httplib::Request& req) const {
  const auto auth = req.get_header_value("Authorization");
  return auth.rfind("Bearer ", 0) == 0 && ConstantTimeEqual(auth.substr(7), options_.admin_token);
}

std::string StudyServer::Client(const httplib::Request& req) const {
  return ClientAddress(req.remote_addr, req.get_header_value("X-Forwarded-For"), store_.config().trusted_proxies);
}

void StudyServer::PostJson(const std::string& path,
                           std::function<void(const httplib::Request&, const std::string&, httplib::Response&)> handler) {
  const auto max = static_cast<size_t>(store_.config().max_body_bytes);
  http_.Post(path, [this, max, handler](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    std::string body;
    bool too_large = false;
    const bool read = reader([&](const char* data, size_t n) {
      if (body.size() + n > max) return !(too_large = true);
      body.append(data, n);
      return true;
    });
    if (too_large || !read) {
      KeepAliveServer::CloseAfterReply(res);  // the rest of the body is still on the wire
      return too_large ? ReplyError(res, 413, "request body too large (server.max_body_bytes = " + std::to_string(max) + ")")
                       : ReplyError(res, 400, "the request body could not be read");
    }
    if (!per_ip_.Allow(Client(req))) return ReplyError(res, 429, "too many requests from this address; slow down and retry");
    handler(req, body, res);
  });
}

bool StudyServer::AdminAllowed(const httplib::Request& req, httplib::Response& res) const {
  std::string token = req.get_param_value("token");
  const auto auth = req.get_header_value("Authorization");
  if (auth.rfind("Bearer ", 0) == 0) token = auth.substr(7);
  if (token.empty()) {
    ReplyError(res, 401, "admin token required (Authorization: Bearer <token> or ?token=)");
    return false;
  }
  if (!ConstantTimeEqual(token, options_.admin_token)) {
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
    if (res.status == 400 || res.status == 413) KeepAliveServer::CloseAfterReply(res);  // httplib gave up on this request's bytes
    if (res.status == 404) ReplyError(res, 404, "no such route (" + req.method + "); see the routes in study_server/study_server.h");
    else if (res.status == 413) ReplyError(res, 413, "request body too large");
    else if (res.status == 400) ReplyError(res, 400, "malformed request");
    else ReplyError(res, res.status, "request failed");
    return HR::Handled;
  }));
  // Before any body is read: refuse what has no route or no bounded body, and close those
  // connections (their bytes are unread). The per-IP limit is in PostJson, after the body.
  http_.set_pre_routing_handler([this](const Request& req, Response& res) {
    const auto refuse = [&](int status, const std::string& message) {
      KeepAliveServer::CloseAfterReply(res);
      ReplyError(res, status, message);
      return HR::Handled;
    };
    // Decoded paths with a NUL or invalid UTF-8 name nothing here (and a NUL would cut a file name short).
    if (req.path.find('\0') != std::string::npos || !IsValidUtf8(req.path)) return refuse(400, "malformed path");
    const bool chunked = req.has_header("Transfer-Encoding");
    const bool has_length = req.has_header("Content-Length");
    if (req.method == "GET" || req.method == "HEAD") {
      if (chunked || (has_length && req.get_header_value("Content-Length") != "0")) return refuse(400, "GET requests take no body");
      return HR::Unhandled;
    }
    if (req.method != "POST") return refuse(405, "method not allowed (GET and POST only)");
    if (req.path != "/api/session" && req.path != "/api/answer" && req.path != "/api/feedback")
      return refuse(404, "no such route (POST); see the routes in study_server/study_server.h");
    if (req.has_header("Content-Encoding") && req.get_header_value("Content-Encoding") != "identity")
      return refuse(415, "compressed request bodies are not accepted");
    if (chunked && req.get_header_value("Transfer-Encoding") != "chunked") return refuse(400, "unsupported Transfer-Encoding");
    if (chunked && has_length) return refuse(400, "Content-Length and Transfer-Encoding together");
    if (!chunked && !has_length) return refuse(411, "a POST needs Content-Length or chunked encoding");
    if (has_length) {
      const auto length = req.get_header_value("Content-Length");
      if (length.empty() || length.size() > 12 || length.find_first_not_of("0123456789") != std::string::npos)
        return refuse(400, "malformed Content-Length");
      if (std::stoull(length) > static_cast<unsigned long long>(store_.config().max_body_bytes))
        return refuse(413, "request body too large (server.max_body_bytes = " + std::to_string(store_.config().max_body_bytes) + ")");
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

  PostJson("/api/session", [this](const Request& req, const std::string& body, Response& res) {
    auto who = ParticipantFromJson(ParseBody(body), store_.config(), req);
    if (!per_participant_.Allow(who.recruitment + ":" + who.external_id))
      return ReplyError(res, 429, "too many requests for this participant; slow down and retry");
    // New participants are limited per address, so one address cannot reserve the study's
    // capacity; resuming is not limited by it.
    const auto address = Client(req);
    const bool limited = !Trusted(req);
    who.may_create = !limited || new_sessions_per_ip_.Available(address);
    const auto outcome = committer_.Start(who);
    if (limited && outcome.status == 200 && outcome.body.value("new_participant", false)) new_sessions_per_ip_.Allow(address);
    if (outcome.status == 200 && outcome.body.value("status", "") == "active")
      clock_.HitDelivered(outcome.body["hit"]["hit_id"].get<std::string>(), SteadyNowMs());
    ReplyJson(res, outcome.status, outcome.body);
  });

  PostJson("/api/answer", [this](const Request& req, const std::string& body, Response& res) {
    const int64_t arrived = SteadyNowMs();
    auto answer = AnswerFromJson(ParseBody(body));
    if (!per_participant_.Allow("hit:" + answer.hit_id))
      return ReplyError(res, 429, "too many answers for this HIT; slow down and retry");
    answer.server_response_ms = Trusted(req) ? std::nan("") : clock_.Elapsed(answer.hit_id, answer.position, arrived);
    const auto outcome = committer_.Submit(answer);
    if (outcome.status == 200 && !outcome.body.value("duplicate", true)) clock_.Answered(answer.hit_id, answer.position, arrived);
    ReplyJson(res, outcome.status, outcome.body);
  });

  PostJson("/api/feedback", [this](const Request&, const std::string& body, Response& res) {
    const auto j = ParseBody(body);
    const auto hit = GetString(j, "hit_id", true);
    if (!IsHitId(hit)) throw ApiError(400, "field 'hit_id' is not a HIT id (32 hex digits)");
    store_.SaveFeedback(hit, GetSecret(j), GetString(j, "text", true, 2000));
    ReplyJson(res, 200, {{"ok", true}});
  });

  http_.Get(R"(/api/image/([0-9a-f]{32})/([0-9]{1,5})/(left|right))", [this](const Request& req, Response& res) {
    const int position = std::stoi(req.matches[2]);
    const auto rel = store_.ImageForItem(req.matches[1], position, req.matches[3]);
    ReplyFile(res, set_root_, rel, true);
    if (res.status == 200) clock_.ImageServed(req.matches[1], position, req.matches[3] == "left", SteadyNowMs());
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
    } catch (const std::invalid_argument&) {
      return ReplyError(res, 400, "unknown export format (csv or json)");  // not echoed
    }
    std::ostringstream out;
    store_.WithDatabase([&](Database& db) { ExportAnswers(db, format, out); });
    res.set_header("Content-Disposition", format == ExportFormat::kCsv ? "attachment; filename=answers.csv" : "attachment; filename=answers.json");
    res.set_content(out.str(), format == ExportFormat::kCsv ? "text/csv" : "application/json");
  });
}

}  // namespace percal::study_server
