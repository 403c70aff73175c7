// The HTTP side of the study: participant API, images, static web client, admin API.
//
// ROUTES (JSON in and out; errors are 4xx/5xx with {"error": "<readable message>"})
//   GET  /                         the participant page (web/index.html)
//   GET  /static/<file>            web client files (web/), traversal-safe (cpp-httplib mount)
//   GET  /api/config               texts and client parameters
//   POST /api/session              create or resume the participant's HIT
//   POST /api/answer               commit one answer; 200 only once it is durable
//   POST /api/feedback             optional free text after the HIT
//   GET  /api/image/<hit>/<pos>/<left|right>   the images of an assigned pair (sides resolved server-side)
//   GET  /admin, /admin/gallery    dashboard and stimulus gallery (pages; data needs the token)
//   GET  /admin/api/summary|stimuli|export?format=csv|json|image/<stimulus>/<gt|perturbed>
// Admin routes need the token: header "Authorization: Bearer <token>" or ?token=<token>.
//
// IDENTITY  The first POST /api/session of a participant id returns a resume secret (32 hex
//           digits) that the page keeps in localStorage; resuming, answering and feedback need
//           it. A session for an id that already has one, without its secret, is refused (409):
//           nobody but the browser that started can resume a HIT, see its completion code or
//           change the stored MTurk assignment. (Participants from databases before schema 5
//           have no secret; the first session claims one.)
// BODIES    Every POST body is read through a content reader bounded by server.max_body_bytes,
//           however it is framed (Content-Length, chunked); a body without either is refused
//           (411), as are other methods, unknown POST routes and compressed bodies. A reply
//           sent before the whole body was read closes the connection (KeepAliveServer::
//           CloseAfterReply), so leftover bytes are never parsed as the next request.
// ADDRESSES The client address is the TCP peer, or the X-Forwarded-For client when the peer is
//           one of server.trusted_proxies; rate limits and the per-address session limit use it.
// TRUSTED   Requests carrying the admin token (Authorization: Bearer, as `percal simulate`
//           sends) skip the per-address session limit and keep the client's response time.
#pragma once

#include <httplib.h>

#include <filesystem>
#include <memory>
#include <string>

#include "study_server/answer_committer.h"
#include "study_server/keep_alive_server.h"
#include "study_server/rate_limiter.h"
#include "study_server/response_clock.h"
#include "study_server/served_stimulus_set.h"
#include "study_server/study_store.h"

namespace percal::study_server {

// Where the web client lives; compiled in, overridable (percal serve --web-dir).
std::filesystem::path DefaultWebDir();

struct ServerOptions {
  std::filesystem::path web_dir = DefaultWebDir();
  std::string admin_token;  // required, at least 8 characters
};

class StudyServer {
 public:
  StudyServer(StudyStore& store, const StimulusSet& set, ServerOptions options);
  ~StudyServer();

  // Binds `host:port` (port 0: any free port) and returns the port; throws on failure.
  int Bind(const std::string& host, int port);
  // Serves until Stop(); returns false if the server failed.
  bool Run();
  void Stop();
  bool IsRunning() const { return http_.is_running(); }
  CommitterStats committer_stats() { return committer_.stats(); }

 private:
  void Routes();
  bool AdminAllowed(const httplib::Request& req, httplib::Response& res) const;
  // True when the request carries the admin token as a bearer token.
  bool Trusted(const httplib::Request& req) const;
  std::string Client(const httplib::Request& req) const;
  // Registers a POST route whose body is read through a bounded content reader.
  void PostJson(const std::string& path, std::function<void(const httplib::Request&, const std::string& body, httplib::Response&)> handler);

  StudyStore& store_;
  std::filesystem::path set_root_;
  ServerOptions options_;
  AnswerCommitter committer_;
  RateLimiter per_ip_, per_participant_, new_sessions_per_ip_;
  ResponseClock clock_;
  int listen_socket_ = -1;
  KeepAliveServer http_;
};

// Replies with a JSON body.
void ReplyJson(httplib::Response& res, int status, const nlohmann::json& body);
// Serves a file from disk if it lies inside `root` (after resolving symlinks); 404 otherwise.
void ReplyFile(httplib::Response& res, const std::filesystem::path& root, const std::string& relative, bool cacheable);

}  // namespace percal::study_server
