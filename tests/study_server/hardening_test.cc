// Issue 14: what an outsider or a dishonest participant can send, from 127.0.0.1 (and other
// loopback source addresses, to play several clients), with the server on a thread. Every
// loop is bounded in count and time. BadInput.* is also its own CTest entry
// (study_server_bad_input): the standing suite of every route x every kind of bad input.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "live_server.h"
#include "study_server/client_address.h"
#include "study_server/study_server.h"
#include "study_server/submit_url.h"
#include "study_server/utf8_text.h"

namespace percal::study_server::testing {
namespace {

using Clock = std::chrono::steady_clock;
const char* kToken = "hardening-admin-token";

long RssKb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A raw TCP connection from a chosen loopback source address.
class Raw {
 public:
  Raw(int port, const char* source = "127.0.0.1") : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in from{};
    from.sin_family = AF_INET;
    inet_pton(AF_INET, source, &from.sin_addr);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&from), sizeof from);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&to), sizeof to) == 0;
  }
  ~Raw() { ::close(fd_); }
  Raw(const Raw&) = delete;
  bool connected() const { return connected_; }
  // False once the peer has closed (or reset) the connection.
  bool Send(const std::string& bytes) {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size());
  }
  // Everything received until the peer closes, `responses` complete responses have arrived,
  // or `timeout_ms` passed.
  std::string Read(int timeout_ms = 3000, size_t responses = 1) {
    std::string data;
    const auto t0 = Clock::now();
    while (MsSince(t0) < timeout_ms && Complete(data) < responses) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char buf[8192];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      data.append(buf, static_cast<size_t>(n));
    }
    return data;
  }
  // True when the peer closes within `timeout_ms` (whatever it sends first).
  bool ClosedWithin(int timeout_ms) {
    const auto t0 = Clock::now();
    while (!closed_ && MsSince(t0) < timeout_ms) Read(timeout_ms, 1000);
    return closed_;
  }

 private:
  static size_t Complete(const std::string& data) {
    size_t n = 0, at = 0;
    for (;;) {
      const auto head_end = data.find("\r\n\r\n", at);
      if (head_end == std::string::npos) return n;
      const auto cl = data.find("Content-Length: ", at);
      const size_t length = cl != std::string::npos && cl < head_end ? std::stoul(data.substr(cl + 16)) : 0;
      if (data.size() < head_end + 4 + length) return n;
      ++n, at = head_end + 4 + length;
    }
  }
  int fd_;
  bool connected_ = false, closed_ = false;
};

int StatusOf(const std::string& response) {
  if (response.rfind("HTTP/1.1 ", 0) != 0) return 0;
  return std::atoi(response.c_str() + 9);
}
std::string BodyOf(const std::string& response) {
  const auto at = response.find("\r\n\r\n");
  return at == std::string::npos ? "" : response.substr(at + 4);
}

std::string PostRequest(const std::string& path, const std::string& body, const std::string& extra_headers = "") {
  return "POST " + path + " HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" + extra_headers +
         "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

StudyConfig HardeningConfig() {
  StudyConfig c;
  c.pairs_per_hit = 6, c.sentinels_per_hit = 2, c.target_answers_per_stimulus = 3;
  c.rate_ip_per_second = 0, c.rate_participant_per_second = 0, c.new_sessions_ip_per_minute = 0;
  c.mturk_submit_origins = {"https://workersandbox.mturk.com", "https://www.mturk.com"};
  return c;
}

class Hardening : public LiveServerTest {
 protected:
  void Start(StudyConfig config) {
    LiveServerTest::Start(config, kToken);
    if (client) client->set_read_timeout(5);
  }
  void SetUp() override { Start(HardeningConfig()); }
  // One request on a fresh raw connection; the whole reply.
  std::string Exchange(const std::string& request, const char* source = "127.0.0.1") {
    Raw raw(port, source);
    EXPECT_TRUE(raw.connected());
    raw.Send(request);
    return raw.Read();
  }
  void ExpectAlive() {
    ASSERT_TRUE(server->IsRunning());
    auto r = client->Get("/healthz");
    ASSERT_TRUE(r) << "the server does not answer";
    EXPECT_EQ(r->status, 200);
  }
  nlohmann::json Session(const std::string& code, const std::string& secret) {
    nlohmann::json body{{"recruitment", "lab"}, {"participant", code}};
    if (!secret.empty()) body["secret"] = secret;
    auto r = client->Post("/api/session", body.dump(), "application/json");
    EXPECT_TRUE(r);
    nlohmann::json j = nlohmann::json::parse(r->body);
    j["http_status"] = r->status;
    return j;
  }
  nlohmann::json Answer(const std::string& hit, int pos, const std::string& secret, double response_ms = 1500,
                        const httplib::Headers& headers = {}) {
    nlohmann::json body{{"client_answer_id", "ans-" + hit.substr(0, 8) + "-" + std::to_string(pos) + "-" + secret.substr(0, 4)},
                        {"hit_id", hit}, {"position", pos}, {"stimulus_id", fixture->ItemColumn(hit, "stimulus_id").at(pos)},
                        {"chosen_side", fixture->ItemColumn(hit, "gt_side").at(pos)}, {"response_ms", response_ms}};
    if (!secret.empty()) body["secret"] = secret;
    auto r = client->Post("/api/answer", headers, body.dump(), "application/json");
    EXPECT_TRUE(r);
    nlohmann::json j = nlohmann::json::parse(r->body);
    j["http_status"] = r->status;
    return j;
  }
  int64_t Rows(const std::string& table) { return fixture->Count("SELECT count(*) FROM " + table); }
};

const std::string kSecretA(32, 'a'), kSecretB(32, 'b');

// --- the standing suite: every route x every kind of bad input ------------------------------

class BadInput : public Hardening {
 protected:
  void SetUp() override {
    auto c = HardeningConfig();
    c.request_timeout_seconds = 1;
    Start(c);
  }
  // Rows of every table the API writes, and the feedback stored.
  std::vector<int64_t> Snapshot() {
    return {Rows("participants"), Rows("hits"), Rows("hit_items"), Rows("answers"), Rows("answer_flags"),
            fixture->Count("SELECT count(*) FROM participants WHERE feedback IS NOT NULL"),
            fixture->Count("SELECT count(*) FROM participants WHERE assignment_id IS NOT NULL AND assignment_id <> ''")};
  }
};

TEST_F(BadInput, EveryRouteRefusesEveryKindOfBadInput) {
  // Legitimate rows first: one participant, one HIT, one answer.
  const std::string hit = Session("legit", kSecretA)["hit"]["hit_id"];
  ASSERT_EQ(Answer(hit, 0, kSecretA)["http_status"], 200);
  const std::string other_hit = Session("legit-2", kSecretB)["hit"]["hit_id"];
  const auto before = Snapshot();
  const std::string stim0 = fixture->ItemColumn(hit, "stimulus_id").at(1);
  const std::string auth = std::string("Authorization: Bearer ") + kToken + "\r\n";
  const std::vector<std::string> get_routes = {"/", "/static/study.js", "/api/config", "/healthz", "/api/image/" + hit + "/1/left",
                                               "/admin", "/admin/gallery", "/admin/api/summary", "/admin/api/stimuli",
                                               "/admin/api/export", "/admin/api/image/exp1-00000/gt"};
  const std::vector<std::string> post_routes = {"/api/session", "/api/answer", "/api/feedback"};
  int tried = 0;
  // Sends one request on its own connection; the reply must be `ok(status)`, JSON when an
  // error, and never echo the byte 0xff.
  auto expect = [&](const std::string& what, const std::string& request, const std::function<bool(int)>& ok) {
    ++tried;
    const auto reply = Exchange(request);
    const int status = StatusOf(reply);
    EXPECT_TRUE(ok(status)) << what << ": got " << status << " " << reply.substr(0, 160);
    if (status >= 400) {
      EXPECT_TRUE(nlohmann::json::accept(BodyOf(reply))) << what << ": the error is not JSON";
    }
    EXPECT_EQ(reply.find('\xff'), std::string::npos) << what << ": raw input echoed";
  };
  const auto is4xx = [](int s) { return s >= 400 && s < 500; };
  const auto ok_or_4xx = [](int s) { return s == 200 || (s >= 400 && s < 500); };
  const std::string bad_utf8 = "\xff\xfe\xc3\x28";

  // invalid UTF-8 and NUL bytes: in the path, the query and the headers of every GET route ...
  for (const auto& route : get_routes) {
    expect("utf8 path " + route, "GET " + route + "%ff HTTP/1.1\r\nHost: x\r\n\r\n", is4xx);
    expect("nul path " + route, "GET " + route + "%00 HTTP/1.1\r\nHost: x\r\n\r\n", is4xx);
    expect("utf8 query " + route, "GET " + route + "?q=%ff&token=" + bad_utf8 + " HTTP/1.1\r\nHost: x\r\n\r\n", ok_or_4xx);
    expect("utf8 headers " + route, "GET " + route + " HTTP/1.1\r\nHost: x\r\nUser-Agent: " + bad_utf8 + "\r\nAuthorization: Bearer " + bad_utf8 + "\r\n\r\n", ok_or_4xx);
    expect("nul header " + route, "GET " + route + " HTTP/1.1\r\nHost: x\r\nX-A: a" + std::string(1, '\0') + "b\r\n\r\n", ok_or_4xx);
    expect("body on a GET " + route, "GET " + route + " HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello", is4xx);
  }
  // ... and in the body of every POST route, with every other kind of bad body.
  const std::string deep_array = std::string(8000, '[') + std::string(8000, ']');
  std::string deep_object = "{\"recruitment\": \"lab\", \"participant\": \"deep\", \"x\": ";
  for (int i = 0; i < 3000; ++i) deep_object += "{\"a\": ";
  deep_object += "1" + std::string(3000, '}') + "}";
  const std::vector<std::pair<std::string, std::string>> bodies = {
      {"utf8 in a string", "{\"recruitment\": \"lab\", \"participant\": \"" + bad_utf8 + "\", \"hit_id\": \"" + bad_utf8 + "\"}"},
      {"utf8 as a key", "{\"" + bad_utf8 + "\": 1}"},
      {"lone surrogate escape", "{\"recruitment\": \"lab\", \"participant\": \"\\ud800\"}"},
      {"raw NUL", std::string("{\"recruitment\": \"lab\", \"participant\": \"a") + '\0' + "b\"}"},
      {"escaped NUL in an id", "{\"recruitment\": \"lab\", \"participant\": \"a\\u0000b\", \"hit_id\": \"a\\u0000\"}"},
      {"deep array", deep_array},
      {"deep object", deep_object},
      {"not an object", "[1, 2, 3]"},
      {"empty", ""},
      {"huge number", "{\"recruitment\": 1e999999, \"hit_id\": -1e999999, \"position\": 1e999999}"},
  };
  for (const auto& route : post_routes)
    for (const auto& [name, body] : bodies) expect(name + " " + route, PostRequest(route, body, "User-Agent: " + bad_utf8 + "\r\n"), is4xx);

  // huge and chunked bodies, missing or contradictory framing, other methods and routes
  for (const auto& route : post_routes) {
    expect("huge Content-Length " + route, "POST " + route + " HTTP/1.1\r\nHost: x\r\nContent-Length: 999999999999\r\n\r\n{", is4xx);
    expect("over the limit " + route, PostRequest(route, "{\"text\": \"" + std::string(20000, 'x') + "\"}"), is4xx);
    std::string chunked = "POST " + route + " HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n";
    for (int i = 0; i < 8; ++i) chunked += "1000\r\n" + std::string(4096, ' ') + "\r\n";
    expect("chunked 32 KiB " + route, chunked + "0\r\n\r\n", is4xx);
    expect("no length " + route, "POST " + route + " HTTP/1.1\r\nHost: x\r\n\r\n{}", is4xx);
    expect("both framings " + route, "POST " + route + " HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n{}", is4xx);
    expect("bad length " + route, "POST " + route + " HTTP/1.1\r\nHost: x\r\nContent-Length: -1\r\n\r\n{}", is4xx);
    expect("gzip " + route, "POST " + route + " HTTP/1.1\r\nHost: x\r\nContent-Encoding: gzip\r\nContent-Length: 2\r\n\r\n{}", is4xx);
    expect("PUT " + route, "PUT " + route + " HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n1\r\n{\r\n0\r\n\r\n", is4xx);
  }
  expect("POST to a GET route", PostRequest("/api/config", "{}"), is4xx);
  expect("POST chunked to an unknown route", "POST /nowhere HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n1\r\n{\r\n0\r\n\r\n", is4xx);
  expect("garbage request line", "\xff\xfe GARBAGE\r\n\r\n", [](int s) { return s == 0 || (s >= 400 && s < 500); });

  // out-of-range numbers
  auto answer_body = [&](const std::string& position, const std::string& ms, const std::string& h, const std::string& secret,
                         const std::string& id, const std::string& stimulus) {
    return "{\"client_answer_id\": \"" + id + "\", \"hit_id\": \"" + h + "\", \"position\": " + position + ", \"stimulus_id\": \"" +
           stimulus + "\", \"chosen_side\": \"left\", \"response_ms\": " + ms + ", \"secret\": \"" + secret + "\"}";
  };
  for (const auto& [position, ms] : std::vector<std::pair<std::string, std::string>>{
           {"1e999999", "1000"}, {"1", "1e999999"}, {"1", "-1e400"}, {"9223372036854775808", "1000"}, {"-1", "1000"},
           {"100001", "1000"}, {"1", "3600001"}, {"1", "-0.5"}, {"1.5", "1000"}, {"1", "NaN"}, {"1", "\"1000\""}})
    expect("numbers " + position + "/" + ms, PostRequest("/api/answer", answer_body(position, ms, hit, kSecretA, "numbers-1", stim0)), is4xx);

  // forged ids and secrets
  expect("unknown HIT", PostRequest("/api/answer", answer_body("1", "1000", std::string(32, 'f'), kSecretA, "forged-1", stim0)), is4xx);
  expect("another's HIT", PostRequest("/api/answer", answer_body("0", "1000", other_hit, kSecretA, "forged-2", stim0)), is4xx);
  expect("no secret", PostRequest("/api/answer", answer_body("1", "1000", hit, "", "forged-3", stim0)), is4xx);
  expect("wrong stimulus", PostRequest("/api/answer", answer_body("1", "1000", hit, kSecretA, "forged-4", "exp1-99999")), is4xx);
  expect("traversal id", PostRequest("/api/answer", answer_body("1", "1000", hit, kSecretA, "../../etc/passwd", stim0)), is4xx);
  expect("session hijack", PostRequest("/api/session", "{\"recruitment\": \"lab\", \"participant\": \"legit\", \"secret\": \"" + kSecretB + "\"}"), is4xx);
  expect("session bad secret", PostRequest("/api/session", "{\"recruitment\": \"lab\", \"participant\": \"new\", \"secret\": \"xyz\"}"), is4xx);
  expect("feedback forged", PostRequest("/api/feedback", "{\"hit_id\": \"" + hit + "\", \"secret\": \"" + kSecretB + "\", \"text\": \"x\"}"), is4xx);
  expect("feedback early", PostRequest("/api/feedback", "{\"hit_id\": \"" + hit + "\", \"secret\": \"" + kSecretA + "\", \"text\": \"x\"}"), is4xx);
  expect("image unknown HIT", "GET /api/image/" + std::string(32, '0') + "/0/left HTTP/1.1\r\nHost: x\r\n\r\n", is4xx);
  expect("image position", "GET /api/image/" + hit + "/99999/left HTTP/1.1\r\nHost: x\r\n\r\n", is4xx);
  expect("admin forged token", "GET /admin/api/summary HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + std::string(20, 'x') + "\r\n\r\n", is4xx);
  expect("admin unknown stimulus", "GET /admin/api/image/exp1-99999/gt HTTP/1.1\r\nHost: x\r\n" + auth + "\r\n", is4xx);
  expect("admin export format", "GET /admin/api/export?format=%ff HTTP/1.1\r\nHost: x\r\n" + auth + "\r\n", is4xx);
  expect("turkSubmitTo userinfo", PostRequest("/api/session", "{\"recruitment\": \"mturk\", \"assignment_id\": \"A9\", \"worker_id\": \"W9\", "
                                                              "\"turk_submit_to\": \"https://www.mturk.com:@evil.example\"}"), is4xx);

  // replays: the acknowledged answer again is acknowledged again (no new row); changed, it is refused
  const std::string legit_id = "ans-" + hit.substr(0, 8) + "-0-" + kSecretA.substr(0, 4);
  const std::string gt0 = fixture->ItemColumn(hit, "gt_side").at(0), s0 = fixture->ItemColumn(hit, "stimulus_id").at(0);
  for (int i = 0; i < 3; ++i) {
    auto r = Answer(hit, 0, kSecretA);
    EXPECT_EQ(r["http_status"], 200);
    EXPECT_EQ(r["duplicate"], true);
  }
  std::string changed = answer_body("0", "1500", hit, kSecretA, legit_id, s0);
  if (gt0 == "left") changed.replace(changed.find("\"left\""), 6, "\"right\"");
  expect("replay changed", PostRequest("/api/answer", changed), is4xx);
  expect("replay to the next position", PostRequest("/api/answer", answer_body("1", "1500", hit, kSecretA, legit_id, stim0)), is4xx);

  // slow headers: cut at request_timeout_seconds (1 s here) while others are served
  {
    std::vector<std::unique_ptr<Raw>> slow;
    for (int i = 0; i < 20; ++i) {
      slow.push_back(std::make_unique<Raw>(port, "127.0.0.3"));
      slow.back()->Send("POST /api/answer HTTP/1.1\r\nHost");
    }
    const auto t0 = Clock::now();
    ExpectAlive();
    EXPECT_LT(MsSince(t0), 1000);
    int closed = 0;
    for (auto& c : slow) closed += c->ClosedWithin(2500) ? 1 : 0;
    EXPECT_EQ(closed, 20) << "slow requests are cut";
  }

  ExpectAlive();
  EXPECT_EQ(Snapshot(), before) << "only the legitimate rows";
  EXPECT_GT(tried, 150);
  std::printf("bad-input suite: %d requests, all refused or harmless; database unchanged\n", tried);
}

// --- 1-3: no request ends the process; replies never echo raw input -------------------------

TEST_F(Hardening, InvalidUtf8InPathQueryHeadersAndBodyOfEveryRouteGets4xxAndTheServerLives) {
  const std::string hit = Session("utf-1", kSecretA)["hit"]["hit_id"];
  const std::vector<std::string> gets = {"/%ff", "/static/%c3%28", "/static/\xff", "/api/config?x=%ff", "/healthz?\xc3(",
                                         "/api/image/" + hit + "/0/left%ff", "/admin/api/summary?token=%ff",
                                         "/admin/api/image/%ff/gt", "/admin/api/export?format=%c3%28"};
  for (const auto& path : gets) {
    const auto reply = Exchange("GET " + path + " HTTP/1.1\r\nHost: x\r\nUser-Agent: \xff\xfe\r\nX-Junk: \xc3(\r\n\r\n");
    const int status = StatusOf(reply);
    EXPECT_TRUE(status == 200 || (status >= 400 && status < 500)) << path << ": " << reply.substr(0, 80);
    EXPECT_EQ(reply.find('\xff'), std::string::npos) << path << ": raw input echoed";
    EXPECT_TRUE(nlohmann::json::accept(BodyOf(reply)) || status == 200) << path;
  }
  for (const char* route : {"/api/session", "/api/answer", "/api/feedback"}) {
    for (const std::string& body : {std::string("{\"recruitment\": \"lab\", \"participant\": \"\xff\xfe\"}"),
                                    std::string("{\"hit_id\": \"\xc3\x28\", \"text\": \"\xed\xa0\x80\"}"), std::string("\xff")}) {
      const auto reply = Exchange(PostRequest(route, body, "User-Agent: \xff\r\n"));
      EXPECT_EQ(StatusOf(reply), 400) << route << ": " << reply.substr(0, 200);
      EXPECT_EQ(reply.find('\xff'), std::string::npos) << route << ": raw input echoed";
      EXPECT_TRUE(nlohmann::json::accept(BodyOf(reply))) << route;
    }
  }
  ExpectAlive();
}

TEST_F(Hardening, AdminSummarySurvivesAUserAgentCutMidCharacterAndInvalidStoredText) {
  const std::string ua = std::string(299, 'M') + "\xc3\xa9";  // 301 bytes: a 300-byte cut splits the é
  auto r = client->Post("/api/session", httplib::Headers{{"User-Agent", ua}},
                        nlohmann::json{{"recruitment", "lab"}, {"participant", "ua-1"}, {"secret", kSecretA}}.dump(), "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  auto summary = client->Get("/admin/api/summary", auth);
  ASSERT_EQ(summary->status, 200) << summary->body;
  EXPECT_EQ(nlohmann::json::parse(summary->body)["participants"][0]["user_agent"], std::string(299, 'M')) << "cut before the é";
  // Text an older percal stored unchecked: shown with U+FFFD, not a 500.
  fixture->store->WithDatabase([](Database& db) { db.Exec("UPDATE participants SET user_agent = 'bad ' || char(255) || x'ff', feedback = x'c328'"); });
  summary = client->Get("/admin/api/summary", auth);
  ASSERT_EQ(summary->status, 200) << summary->body;
  EXPECT_NE(summary->body.find("bad \xc3\xbf\xEF\xBF\xBD"), std::string::npos) << "U+FFFD for the invalid byte";
  EXPECT_EQ(client->Get("/admin/api/export?format=json", auth)->status, 200);
}

TEST_F(Hardening, OutOfRangeNumbersAre400NotServerErrors) {
  const std::string hit = Session("num-1", kSecretA)["hit"]["hit_id"];
  for (const char* number : {"1e999999", "-1e999999", "1e400", "123456789012345678901234567890"}) {
    for (const char* field : {"response_ms", "position"}) {
      nlohmann::json good{{"client_answer_id", "num-answer-1"}, {"hit_id", hit}, {"position", 0},
                          {"stimulus_id", fixture->ItemColumn(hit, "stimulus_id").at(0)}, {"chosen_side", "left"},
                          {"response_ms", 1500}, {"secret", kSecretA}};
      std::string body = good.dump();
      const std::string key = std::string("\"") + field + "\":";
      const auto at = body.find(key) + key.size();
      body.replace(at, body.find_first_of(",}", at) - at, number);
      auto r = client->Post("/api/answer", body, "application/json");
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 400) << field << "=" << number << ": " << r->body;
    }
  }
  EXPECT_EQ(Rows("answers"), 0);
}

// --- 4-6: limits ---------------------------------------------------------------------------

TEST_F(Hardening, BodyLimitHoldsForChunkedAndUnframedBodies) {
  // 1 MiB chunked: refused once the limit (16 KiB) is passed, connection closed, nothing stored.
  {
    Raw raw(port);
    raw.Send("POST /api/session HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n");
    const std::string chunk(64 << 10, ' ');
    char size[16];
    std::snprintf(size, sizeof size, "%zx\r\n", chunk.size());
    const long rss_before = RssKb();
    std::string reply;
    for (int i = 0; i < 16 && reply.empty(); ++i) {  // 1 MiB, stopping as soon as the server has answered
      if (!raw.Send(size + chunk + "\r\n")) break;
      reply = raw.Read(30);
    }
    if (reply.empty()) reply = raw.Read();
    EXPECT_EQ(StatusOf(reply), 413) << reply.substr(0, 200);
    EXPECT_LT(RssKb() - rss_before, 20 * 1024) << "the body was not buffered";
    EXPECT_TRUE(raw.ClosedWithin(2000));
  }
  // A small chunked body is fine.
  {
    const std::string json = nlohmann::json{{"recruitment", "lab"}, {"participant", "chunky"}, {"secret", kSecretA}}.dump();
    char size[16];
    std::snprintf(size, sizeof size, "%zx\r\n", json.size());
    const auto reply = Exchange("POST /api/session HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n" + std::string(size) + json + "\r\n0\r\n\r\n");
    EXPECT_EQ(StatusOf(reply), 200) << reply.substr(0, 300);
  }
  // No Content-Length, no chunking: 411 at once (not a read until the peer closes).
  {
    Raw raw(port);
    const auto t0 = Clock::now();
    raw.Send("POST /api/session HTTP/1.1\r\nHost: x\r\n\r\n{\"recruitment\": \"lab\"");
    EXPECT_EQ(StatusOf(raw.Read()), 411);
    EXPECT_LT(MsSince(t0), 1000);
  }
  // A claimed 200 MiB Content-Length: 413 at once, without reading it.
  {
    Raw raw(port);
    const auto t0 = Clock::now();
    raw.Send("POST /api/answer HTTP/1.1\r\nHost: x\r\nContent-Length: 209715200\r\n\r\n{");
    EXPECT_EQ(StatusOf(raw.Read()), 413);
    EXPECT_LT(MsSince(t0), 1000);
    EXPECT_TRUE(raw.ClosedWithin(2000));
  }
  EXPECT_EQ(Rows("participants"), 1) << "only the small chunked session";
  ExpectAlive();
}

TEST_F(Hardening, EarlyRepliesKeepKeepAliveConnectionsInStep) {
  TearDown();
  auto c = HardeningConfig();
  c.rate_ip_per_second = 0.001, c.rate_ip_burst = 1;
  Start(c);
  Raw raw(port);
  const std::string body = nlohmann::json{{"recruitment", "lab"}, {"participant", "nat-1"}, {"secret", kSecretA}}.dump();
  // Pipelined on one connection: 200, then 429 (its body must not be parsed as a request), then GET.
  ASSERT_TRUE(raw.Send(PostRequest("/api/session", body) + PostRequest("/api/session", body) + "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n"));
  const auto replies = raw.Read(3000, 3);
  std::vector<int> statuses;
  for (size_t at = 0; (at = replies.find("HTTP/1.1 ", at)) != std::string::npos; at += 9) statuses.push_back(std::atoi(replies.c_str() + at + 9));
  EXPECT_EQ(statuses, (std::vector<int>{200, 429, 200})) << replies;
  // An early refusal before the body (413 on Content-Length) closes the connection instead.
  Raw second(port);
  second.Send("POST /api/answer HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999\r\n\r\nGET /healthz HTTP/1.1\r\n\r\n");
  const auto r2 = second.Read(2000, 2);
  EXPECT_EQ(StatusOf(r2), 413);
  EXPECT_EQ(r2.find("HTTP/1.1 200"), std::string::npos) << "bytes after an unread body were parsed as a request";
  EXPECT_TRUE(second.ClosedWithin(2000));
}

TEST_F(Hardening, TwoHundredSlowHeaderConnectionsDoNotLockOthersOut) {
  TearDown();
  auto c = HardeningConfig();
  c.threads = 64, c.max_connections_per_address = 16;
  Start(c);
  std::vector<std::unique_ptr<Raw>> slow;
  for (int i = 0; i < 200; ++i) {
    slow.push_back(std::make_unique<Raw>(port, "127.0.0.2"));
    slow.back()->Send("G");  // one byte of a request line, then nothing
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int i = 0; i < 5; ++i) {
    const auto t0 = Clock::now();
    auto r = client->Get("/healthz");
    ASSERT_TRUE(r) << "healthz failed with 200 slow connections open";
    EXPECT_EQ(r->status, 200);
    EXPECT_LT(MsSince(t0), 1000);
    for (auto& s : slow) s->Send("E");  // keep them trickling
  }
  // Each of them is held at most request_timeout_seconds, or refused over the per-address limit.
  int closed = 0;
  for (auto& s : slow) closed += s->ClosedWithin(20) ? 1 : 0;
  EXPECT_GE(closed, 200 - 16) << "connections over the per-address limit are closed";
}

TEST_F(Hardening, SlowRequestsAreCutAtTheRequestTimeoutAndIdleKeepAlivesGiveWay) {
  TearDown();
  auto c = HardeningConfig();
  c.threads = 4, c.request_timeout_seconds = 1, c.keep_alive_seconds = 60;
  Start(c);
  {
    Raw slow(port);
    const auto t0 = Clock::now();
    bool closed = false;
    for (int i = 0; i < 30 && !closed; ++i) {  // one byte every 100 ms, for at most 3 s
      slow.Send("G");
      closed = slow.ClosedWithin(100);
    }
    EXPECT_TRUE(closed);
    EXPECT_LT(MsSince(t0), 2500) << "a trickling request is cut at request_timeout_seconds";
  }
  // Four idle keep-alive connections hold all four threads; a fifth client is still served.
  std::vector<std::unique_ptr<Raw>> idle;
  for (int i = 0; i < 4; ++i) {
    idle.push_back(std::make_unique<Raw>(port));
    idle.back()->Send("GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_EQ(StatusOf(idle.back()->Read()), 200);
  }
  const auto t0 = Clock::now();
  auto r = client->Get("/healthz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_LT(MsSince(t0), 1000) << "idle keep-alive connections close while a new one waits for a thread";
}

// --- 7-8: identity and capacity ------------------------------------------------------------

TEST_F(Hardening, OnlyTheSecretResumesAnswersOrSeesTheCompletion) {
  const auto first = Session("victim", kSecretA);
  ASSERT_EQ(first["http_status"], 200);
  EXPECT_EQ(first["secret"], kSecretA);
  const std::string hit = first["hit"]["hit_id"];
  // A retry of the first session (its reply lost) with the same secret: the same HIT.
  EXPECT_EQ(Session("victim", kSecretA)["hit"]["hit_id"], hit);
  // A stranger with the victim's id: refused, learns nothing.
  for (const std::string& secret : {std::string(), kSecretB}) {
    const auto stranger = Session("victim", secret);
    EXPECT_EQ(stranger["http_status"], 409) << stranger.dump();
    EXPECT_EQ(stranger.dump().find(hit), std::string::npos);
    EXPECT_FALSE(stranger.contains("secret"));
  }
  EXPECT_EQ(Answer(hit, 0, "")["http_status"], 403);
  EXPECT_EQ(Answer(hit, 0, kSecretB)["http_status"], 403);
  EXPECT_EQ(Rows("answers"), 0);
  for (int p = 0; p < 6; ++p) ASSERT_EQ(Answer(hit, p, kSecretA)["http_status"], 200);
  const auto done = Session("victim", kSecretA);
  EXPECT_EQ(done["status"], "already_done");
  EXPECT_TRUE(done["completion"].contains("code"));
  EXPECT_EQ(Session("victim", kSecretB)["http_status"], 409) << "no completion code for a stranger";
  auto fb = client->Post("/api/feedback", nlohmann::json{{"hit_id", hit}, {"secret", kSecretB}, {"text", "forged"}}.dump(), "application/json");
  EXPECT_EQ(fb->status, 403);
  // MTurk: a stranger cannot overwrite the stored assignment or submit target.
  nlohmann::json mturk{{"recruitment", "mturk"}, {"assignment_id", "ASSIGN1"}, {"worker_id", "W1"},
                       {"turk_submit_to", "https://www.mturk.com"}, {"secret", kSecretA}};
  ASSERT_EQ(client->Post("/api/session", mturk.dump(), "application/json")->status, 200);
  mturk["assignment_id"] = "EVIL", mturk["turk_submit_to"] = "https://workersandbox.mturk.com", mturk["secret"] = kSecretB;
  EXPECT_EQ(client->Post("/api/session", mturk.dump(), "application/json")->status, 409);
  EXPECT_EQ(fixture->Count("SELECT count(*) FROM participants WHERE assignment_id = 'ASSIGN1' AND turk_submit_to = 'https://www.mturk.com'"), 1);
}

TEST_F(Hardening, NewParticipantsAreLimitedPerAddressAndIdleReservationsLapse) {
  TearDown();
  auto c = HardeningConfig();
  c.new_sessions_ip_per_minute = 0.001, c.new_sessions_ip_burst = 3, c.reservation_minutes = 2, c.hit_timeout_minutes = 30;
  c.min_response_ms = 0;  // these answers come at once; their counts are what is checked
  Start(c);
  std::vector<std::string> hits;
  for (int i = 0; i < 3; ++i) {
    const auto s = Session("cap-" + std::to_string(i), kSecretA);
    ASSERT_EQ(s["http_status"], 200);
    hits.push_back(s["hit"]["hit_id"]);
  }
  EXPECT_EQ(Session("cap-9", kSecretA)["http_status"], 429) << "a fourth new participant from this address";
  EXPECT_EQ(Session("cap-0", kSecretA)["http_status"], 200) << "resuming is not limited";
  EXPECT_EQ(Rows("participants"), 3);
  // One of them answers; the others only hold their reservation.
  ASSERT_EQ(Answer(hits[0], 0, kSecretA)["http_status"], 200);
  httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  auto idle = nlohmann::json::parse(client->Get("/admin/api/summary", auth)->body)["idle_reservations"];
  ASSERT_EQ(idle.size(), 2u) << idle.dump();
  EXPECT_EQ(idle[0]["n_items"], 6);
  auto held = [&] {
    int64_t n = 0;
    for (const auto& [id, count] : fixture->store->AssignmentCounts()) n += count;
    return n;
  };
  EXPECT_EQ(held(), 3 * 4);
  fixture->now += 2 * 60000 + 1;  // the reservations lapse; the answered HIT runs on
  EXPECT_EQ(held(), 4);
  fixture->ExpectValidCountsConsistent();
  EXPECT_TRUE(nlohmann::json::parse(client->Get("/admin/api/summary", auth)->body)["idle_reservations"].empty());
  EXPECT_EQ(Answer(hits[0], 1, kSecretA)["http_status"], 200);
  EXPECT_EQ(Answer(hits[1], 0, kSecretA)["http_status"], 410) << "a lapsed reservation";
}

// --- 9-11 ------------------------------------------------------------------------------------

TEST(SubmitUrl, ParsedNotPrefixMatched) {
  const std::vector<std::string> allowed = {"https://www.mturk.com", "https://workersandbox.mturk.com"};
  for (const char* ok : {"https://www.mturk.com", "https://www.mturk.com/", "https://WWW.MTurk.com:443/mturk/externalSubmit",
                         "https://workersandbox.mturk.com?x=1"})
    EXPECT_TRUE(AllowedSubmitUrl(ok, allowed)) << ok;
  for (const char* bad : {"https://www.mturk.com:@evil.example", "https://www.mturk.com:443@evil.example",
                          "https://user:pw@www.mturk.com", "http://www.mturk.com", "https://www.mturk.com.evil.example",
                          "https://www.mturk.com:8443", "https://evil.example/https://www.mturk.com", "javascript:alert(1)",
                          "https://www.mturk.com/\"><script>", "https://www.mturk.com\\@evil.example", "//www.mturk.com", ""})
    EXPECT_FALSE(AllowedSubmitUrl(bad, allowed)) << bad;
  EXPECT_TRUE(AllowedSubmitUrl("http://127.0.0.1:8123/", {"http://127.0.0.1:8123"})) << "a loopback test platform";
  EXPECT_FALSE(AllowedSubmitUrl("http://127.0.0.1:8124/", {"http://127.0.0.1:8123"}));
  EXPECT_NE(CheckSubmitOrigin("http://www.mturk.com"), "");
  EXPECT_NE(CheckSubmitOrigin("https://www.mturk.com/path"), "");
  EXPECT_EQ(CheckSubmitOrigin("https://www.mturk.com"), "");
}

TEST_F(Hardening, TurkSubmitToWithUserInfoIsRefused) {
  for (const char* url : {"https://www.mturk.com:@evil.example", "https://www.mturk.com:443@evil.example"}) {
    auto r = client->Post("/api/session", nlohmann::json{{"recruitment", "mturk"}, {"assignment_id", "A1"}, {"worker_id", "W2"},
                                                         {"turk_submit_to", url}, {"secret", kSecretA}}.dump(), "application/json");
    EXPECT_EQ(r->status, 400) << url;
    EXPECT_EQ(r->body.find("evil"), std::string::npos) << "not echoed";
  }
  EXPECT_EQ(Rows("participants"), 0);
}

TEST_F(Hardening, TooFastIsJudgedOnTheServersClockAndBothTimesAreKept) {
  const auto s = Session("clock-1", kSecretA);
  const std::string hit = s["hit"]["hit_id"];
  auto load = [&](int pos) {
    for (const char* side : {"left", "right"}) ASSERT_EQ(client->Get(("/api/image/" + hit + "/" + std::to_string(pos) + "/" + side).c_str())->status, 200);
  };
  load(0);
  ASSERT_EQ(Answer(hit, 0, kSecretA, 5000)["http_status"], 200);  // claims 5 s, arrives at once
  load(1);
  std::this_thread::sleep_for(std::chrono::milliseconds(450));  // > min_response_ms (400)
  ASSERT_EQ(Answer(hit, 1, kSecretA, 100)["http_status"], 200);  // claims 0.1 s, took 0.45 s
  httplib::Headers trusted = {{"Authorization", std::string("Bearer ") + kToken}};
  ASSERT_EQ(Answer(hit, 2, kSecretA, 1500, trusted)["http_status"], 200);  // the study's own simulation: client figure
  httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  const auto rows = nlohmann::json::parse(client->Get("/admin/api/export?format=json", auth)->body);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["response_ms"], 5000.0);
  EXPECT_LT(rows[0]["server_response_ms"].get<double>(), 400);
  EXPECT_EQ(rows[0]["flag_reasons"], "too_fast");
  EXPECT_EQ(rows[1]["response_ms"], 100.0);
  EXPECT_GE(rows[1]["server_response_ms"].get<double>(), 440);
  EXPECT_EQ(rows[1]["flag_reasons"], "");
  EXPECT_TRUE(rows[2]["server_response_ms"].is_null());
  EXPECT_EQ(rows[2]["flag_reasons"], "");
}

TEST(ClientAddress, ForwardedForIsBelievedOnlyFromTrustedProxies) {
  const std::vector<std::string> proxies = {"10.0.0.1", "10.0.0.2"};
  EXPECT_EQ(ClientAddress("10.0.0.1", "203.0.113.5", proxies), "203.0.113.5");
  EXPECT_EQ(ClientAddress("10.0.0.1", "198.51.100.1, 203.0.113.5", proxies), "203.0.113.5") << "the rightmost untrusted hop";
  EXPECT_EQ(ClientAddress("10.0.0.1", "203.0.113.5, 10.0.0.2", proxies), "203.0.113.5");
  EXPECT_EQ(ClientAddress("192.0.2.9", "203.0.113.5", proxies), "192.0.2.9") << "an untrusted peer's header is ignored";
  EXPECT_EQ(ClientAddress("10.0.0.1", "not-an-ip", proxies), "10.0.0.1");
  EXPECT_EQ(ClientAddress("10.0.0.1", "", proxies), "10.0.0.1");
  EXPECT_EQ(ClientAddress("10.0.0.1", "2001:db8::1", proxies), "2001:db8::1");
}

TEST_F(Hardening, RateLimitsUseTheForwardedClientBehindATrustedProxy) {
  for (bool trusted : {false, true}) {
    TearDown();
    auto c = HardeningConfig();
    c.rate_ip_per_second = 0.001, c.rate_ip_burst = 2;
    if (trusted) c.trusted_proxies = {"127.0.0.1"};
    Start(c);
    auto post = [&](const std::string& forwarded) {
      return client->Post("/api/feedback", httplib::Headers{{"X-Forwarded-For", forwarded}}, "{}", "application/json")->status;
    };
    EXPECT_EQ(post("203.0.113.5"), 400);
    EXPECT_EQ(post("203.0.113.5"), 400);
    EXPECT_EQ(post("203.0.113.5"), 429);
    EXPECT_EQ(post("203.0.113.6"), trusted ? 400 : 429) << (trusted ? "another client behind the proxy" : "the header is not believed");
  }
}

// --- 12 --------------------------------------------------------------------------------------

TEST(StimulusSetCheck, AUsedDatabaseRefusesAnotherSetAndASupersetNeedsTheFlag) {
  const auto dir = FreshTempDir("setcheck");
  const auto small = StimulusSet::Load(WriteSyntheticSet(dir / "a", {10, 2}));  // exp1-00000..09, sent-0010..11
  const auto other = StimulusSet::Load(WriteSyntheticSet(dir / "b", {14, 2}));  // exp1-00000..13, sent-0014..15
  auto larger = small;                                                            // small + exp1-00010..13
  for (const auto& s : other.stimuli)
    if (s.kind == common::StimulusKind::kTrial && s.id >= "exp1-00010") larger.stimuli.push_back(s);
  StudyStore store(":memory:", StudyConfig{});
  store.ImportStimuli(small);
  store.ImportStimuli(small);  // the same set again: fine
  try {
    store.ImportStimuli(other);
    ADD_FAILURE() << "another set was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2 stimuli that this set lacks (sent-0010, sent-0011)"), std::string::npos) << e.what();
  }
  try {
    store.ImportStimuli(larger);
    ADD_FAILURE() << "a superset was accepted without the flag";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-added-stimuli"), std::string::npos) << e.what();
  }
  store.ImportStimuli(larger, true);
  EXPECT_EQ(store.AssignmentCounts().size(), 14u);
  EXPECT_THROW(store.ImportStimuli(small), std::invalid_argument) << "now the smaller set lacks stimuli";
  std::filesystem::remove_all(dir);
}

TEST(StimulusSetCheck, PercalServeRefusesAnotherSetOnAUsedDatabaseWithExitStatus2) {
  const auto dir = FreshTempDir("setcheck_cli");
  const auto a = WriteSyntheticSet(dir / "a", {10, 2});
  const auto b = WriteSyntheticSet(dir / "b", {14, 2});
  const auto db = dir / "study.sqlite";
  {
    StudyStore store(db.string(), StudyConfig{});
    store.ImportStimuli(StimulusSet::Load(a));
  }
  std::ofstream(dir / "study.json") << "{}";
  const std::string cmd = std::string(PERCAL_BINARY_DIR) + "/bin/percal serve '" + b.string() + "' --db '" + db.string() +
                          "' --config '" + (dir / "study.json").string() + "' --port 0 --admin-token cli-test-token 2>&1";
  FILE* out = popen(cmd.c_str(), "r");
  ASSERT_NE(out, nullptr);
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, out)) text += buf;
  const int status = pclose(out);
  ASSERT_TRUE(WIFEXITED(status)) << text;
  EXPECT_EQ(WEXITSTATUS(status), 2) << text;
  EXPECT_NE(text.find("stimuli that this set lacks (sent-0010, sent-0011)"), std::string::npos) << text;
  EXPECT_EQ(text.find("listening"), std::string::npos) << "it must not start";
  std::filesystem::remove_all(dir);
}

TEST(Utf8Text, ReplacesInvalidSequencesAndCutsOnCharacterBoundaries) {
  EXPECT_EQ(SafeUtf8("abc"), "abc");
  EXPECT_EQ(SafeUtf8("a\xff" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(SafeUtf8("\xc3\xa9\xc3\xa9", 3), "\xc3\xa9");
  EXPECT_EQ(SafeUtf8("\xed\xa0\x80"), "\xEF\xBF\xBD\xEF\xBF\xBD\xEF\xBF\xBD") << "a surrogate";
  EXPECT_EQ(SafeUtf8("\xc0\xaf"), "\xEF\xBF\xBD\xEF\xBF\xBD") << "overlong";
  EXPECT_TRUE(IsValidUtf8(SafeUtf8(std::string("\xf4\x90\x80\x80 \xe2\x82"))));
  EXPECT_EQ(SafeUtf8("\xf0\x9f\x98\x80", 3), "");
}

}  // namespace
}  // namespace percal::study_server::testing
