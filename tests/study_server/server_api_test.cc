// API tests: the server runs on a thread (as cpp-httplib's own tests do) over loopback.
#include <gtest/gtest.h>
#include <httplib.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "live_server.h"
#include "storage/answers_export_columns.h"
#include "study_server/study_server.h"
#include "common/file_contents.h"

namespace percal::study_server::testing {
namespace {

const char* kToken = "test-admin-token";

// The column list of docs/formats.md, in order (the one definition; the view's SQL repeats it).
const std::vector<std::string> kExportColumns(storage::kAnswersExportColumns.begin(),
                                              storage::kAnswersExportColumns.end());

StudyConfig ApiConfig() {
  StudyConfig c;
  c.pairs_per_hit = 6, c.sentinels_per_hit = 2, c.target_answers_per_stimulus = 3;
  c.rate_ip_per_second = 0;  // the rate-limit test turns it on
  c.mturk_submit_origins = {"https://workersandbox.mturk.com"};
  c.new_sessions_ip_per_minute = 0;  // the limit tests turn it on
  return c;
}

class ServerApi : public LiveServerTest {
 protected:
  void Start(StudyConfig config) { LiveServerTest::Start(config, kToken); }
  void SetUp() override { Start(ApiConfig()); }
  httplib::Result Post(const std::string& path, const std::string& body) { return client->Post(path.c_str(), body, "application/json"); }
  httplib::Result Post(const std::string& path, const nlohmann::json& body) { return Post(path, body.dump()); }
  static nlohmann::json Body(const httplib::Result& r) { return nlohmann::json::parse(r->body); }
  // Asserts a 4xx with a JSON error message containing `words`.
  static void ExpectError(const httplib::Result& r, int status, const std::string& words) {
    ASSERT_TRUE(r) << "no response";
    EXPECT_EQ(r->status, status) << r->body;
    const auto j = nlohmann::json::parse(r->body, nullptr, false);
    ASSERT_TRUE(j.is_object() && j.contains("error")) << r->body;
    EXPECT_NE(j["error"].get<std::string>().find(words), std::string::npos) << j["error"];
  }
  nlohmann::json LabSession(const std::string& code) {
    auto r = Post("/api/session", nlohmann::json{{"recruitment", "lab"}, {"participant", code}, {"secret", StoreFixture::SecretFor("lab:" + code)}});
    EXPECT_EQ(r->status, 200) << r->body;
    return Body(r);
  }
  nlohmann::json AnswerJson(const std::string& hit, int pos, const std::string& side, const std::string& id) {
    return {{"client_answer_id", id}, {"hit_id", hit}, {"position", pos},
            {"stimulus_id", fixture->ItemColumn(hit, "stimulus_id").at(pos)}, {"chosen_side", side}, {"response_ms", 1234.5},
            {"secret", fixture->SecretOfHit(hit)}};
  }

};

TEST_F(ServerApi, ServesPagesAndStaticFilesButNothingOutside) {
  auto r = client->Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("<script src=\"/static/study.js\">"), std::string::npos);
  EXPECT_EQ(client->Get("/static/study.js")->status, 200);
  EXPECT_EQ(client->Get("/admin")->status, 200);
  for (const char* path : {"/static/../CMakeLists.txt", "/static/%2e%2e/CMakeLists.txt", "/static/..%2f..%2fCMakeLists.txt",
                           "/static//etc/passwd", "/../../etc/passwd"}) {
    auto bad = client->Get(path);
    ASSERT_TRUE(bad) << path;
    EXPECT_GE(bad->status, 400) << path;
    EXPECT_EQ(bad->body.find("cmake_minimum_required"), std::string::npos) << path;
    EXPECT_EQ(bad->body.find("root:"), std::string::npos) << path;
  }
  ExpectError(client->Get("/no/such/route"), 404, "no such route");
}

TEST_F(ServerApi, ConfigCarriesTextsButNoSecrets) {
  auto r = client->Get("/api/config");
  ASSERT_EQ(r->status, 200);
  const auto j = Body(r);
  EXPECT_EQ(j["texts"]["question"], "Select the image where the orientation of the virtual object looks most natural to you");
  EXPECT_EQ(r->body.find("CHECKFAIL"), std::string::npos);
}

TEST_F(ServerApi, SessionRejectsBadInput) {
  ExpectError(Post("/api/session", std::string("{not json")), 400, "malformed JSON");
  ExpectError(Post("/api/session", std::string("[1,2]")), 400, "JSON object");
  ExpectError(Post("/api/session", nlohmann::json::object()), 400, "recruitment");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "facebook"}}), 400, "mturk, prolific or lab");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "lab"}, {"participant", "<script>alert(1)</script>"}}), 400, "not a valid id");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "lab"}, {"participant", 7}}), 400, "must be a string");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "prolific"}}), 400, "prolific_pid");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "mturk"}, {"assignment_id", "ASSIGNMENT_ID_NOT_AVAILABLE"},
                                                  {"worker_id", "W1"}, {"turk_submit_to", "https://workersandbox.mturk.com"}}),
              400, "preview");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "mturk"}, {"assignment_id", "A1"}, {"worker_id", "W1"},
                                                  {"turk_submit_to", "https://evil.example.com"}}),
              400, "not an allowed MTurk submit host");
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "mturk"}, {"assignment_id", "A1"}, {"worker_id", "W1"},
                                                  {"turk_submit_to", "https://workersandbox.mturk.com.evil.com"}}),
              400, "not an allowed");
  ExpectError(Post("/api/session", std::string(20000, ' ')), 413, "too large");
  EXPECT_EQ(fixture->Count("SELECT count(*) FROM participants"), 0) << "nothing written for refused requests";
}

TEST_F(ServerApi, AParticipantCompletesAHitOverHttp) {
  const auto s = LabSession("lab-1");
  ASSERT_EQ(s["status"], "active");
  EXPECT_FALSE(s.dump().find("sentinel") != std::string::npos) << "the client must not learn which pairs are sentinels";
  const std::string hit = s["hit"]["hit_id"];
  const auto gt = fixture->ItemColumn(hit, "gt_side");
  nlohmann::json last;
  for (int p = 0; p < 6; ++p) {
    auto r = Post("/api/answer", AnswerJson(hit, p, gt[p], "cid-" + std::to_string(p) + "-abcdef"));
    ASSERT_EQ(r->status, 200) << r->body;
    last = Body(r);
    EXPECT_EQ(last["answered"], p + 1);
  }
  EXPECT_EQ(last["done"], true);
  EXPECT_EQ(last["completion"]["code"].get<std::string>().size(), 10u);
  // A retry of an acknowledged answer after the end: the same acknowledgement.
  auto retry = Post("/api/answer", AnswerJson(hit, 5, gt[5], "cid-5-abcdef"));
  EXPECT_EQ(retry->status, 200);
  EXPECT_EQ(Body(retry)["duplicate"], true);
  ExpectError(Post("/api/answer", AnswerJson(hit, 5, gt[5], "cid-new-abcdef")), 409, "finished");
  EXPECT_EQ(LabSession("lab-1")["status"], "already_done");
  EXPECT_EQ(fixture->Count("SELECT count(*) FROM answers"), 6);
}

TEST_F(ServerApi, AnswerRejectsBadInput) {
  const std::string hit = LabSession("lab-2")["hit"]["hit_id"];
  const auto good = AnswerJson(hit, 0, "left", "good-answer-1");
  auto with = [&](const char* key, const nlohmann::json& value) {
    auto j = good;
    if (value.is_discarded()) j.erase(key);
    else j[key] = value;
    return j;
  };
  const auto drop = nlohmann::json(nlohmann::json::value_t::discarded);
  ExpectError(Post("/api/answer", std::string("{\"hit_id\": ")), 400, "malformed JSON");
  ExpectError(Post("/api/answer", with("client_answer_id", drop)), 400, "client_answer_id");
  ExpectError(Post("/api/answer", with("client_answer_id", "short")), 400, "at least 8");
  ExpectError(Post("/api/answer", with("client_answer_id", "../../etc/passwd")), 400, "not a valid id");
  ExpectError(Post("/api/answer", with("hit_id", "not-a-hit")), 400, "32 hex");
  ExpectError(Post("/api/answer", with("hit_id", std::string(32, 'f'))), 404, "unknown HIT");
  ExpectError(Post("/api/answer", with("position", 0.5)), 400, "integer");
  ExpectError(Post("/api/answer", with("position", -1)), 400, "out of range");
  ExpectError(Post("/api/answer", with("position", 3)), 409, "out of order");
  ExpectError(Post("/api/answer", with("stimulus_id", "exp1-99999")), 409, "not the pair assigned");
  ExpectError(Post("/api/answer", with("chosen_side", "up")), 400, "left or right");
  ExpectError(Post("/api/answer", with("response_ms", -3)), 400, "response_ms");
  ExpectError(Post("/api/answer", with("response_ms", "fast")), 400, "response_ms");
  // Another participant's HIT: refused on the resume secret before anything else.
  const std::string other = LabSession("lab-3")["hit"]["hit_id"];
  auto foreign = good;
  foreign["hit_id"] = other;
  ExpectError(Post("/api/answer", foreign), 403, "belongs to another session");
  EXPECT_EQ(fixture->Count("SELECT count(*) FROM answers"), 0);
  EXPECT_EQ(Post("/api/answer", good)->status, 200);
}

TEST_F(ServerApi, ImagesAreResolvedServerSideAndValidated) {
  const auto s = LabSession("lab-4");
  const std::string hit = s["hit"]["hit_id"];
  const auto gt = fixture->ItemColumn(hit, "gt_side");
  const auto stimulus = fixture->ItemColumn(hit, "stimulus_id");
  const auto& item = s["hit"]["items"][0];
  auto r = client->Get(item["left"].get<std::string>().c_str());
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
  const std::string expected = common::ReadFileContents(fixture->set_dir / "images" / (stimulus[0] + (gt[0] == "left" ? "_gt.png" : "_perturbed.png")));
  EXPECT_EQ(r->body, expected) << "the left image is the one the stored side says";
  EXPECT_EQ(item["left"].get<std::string>().find("gt"), std::string::npos) << "URLs must not reveal the ground truth";
  ExpectError(client->Get(("/api/image/" + hit + "/99/left").c_str()), 404, "no pair");
  ExpectError(client->Get(("/api/image/" + hit + "/0/top").c_str()), 400, "image URLs");
  ExpectError(client->Get("/api/image/..%2f..%2fmanifest.jsonl/0/left"), 400, "image URLs");
  ExpectError(client->Get(("/api/image/" + std::string(32, '0') + "/0/left").c_str()), 404, "no pair");
}

TEST_F(ServerApi, AdminRoutesNeedTheToken) {
  for (const char* path : {"/admin/api/summary", "/admin/api/stimuli", "/admin/api/export?format=csv", "/admin/api/image/exp1-00000/gt"}) {
    ExpectError(client->Get(path), 401, "admin token required");
    ExpectError(client->Get((std::string(path) + (std::strchr(path, '?') ? "&" : "?") + "token=wrong-token").c_str()), 403, "wrong admin token");
    httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
    EXPECT_EQ(client->Get(path, auth)->status, 200) << path;
  }
  httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  ExpectError(client->Get("/admin/api/image/exp1-99999/gt", auth), 404, "unknown stimulus");
  ExpectError(client->Get("/admin/api/export?format=xml", auth), 400, "unknown export format");
  EXPECT_EQ(client->Get("/admin/api/image/..%2fmanifest.jsonl/gt", auth)->status, 404);
}

TEST_F(ServerApi, ExportHasTheDocumentedColumnsJoinedWithMetadata) {
  const std::string hit = LabSession("lab-5")["hit"]["hit_id"];
  fixture->AnswerAll(hit);
  httplib::Headers auth = {{"Authorization", std::string("Bearer ") + kToken}};
  auto csv = client->Get("/admin/api/export?format=csv", auth);
  ASSERT_EQ(csv->status, 200);
  std::istringstream lines(csv->body);
  std::string header;
  std::getline(lines, header);
  std::vector<std::string> columns;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) columns.push_back(c);
  EXPECT_EQ(columns, kExportColumns);
  int rows = 0;
  for (std::string l; std::getline(lines, l);) rows += !l.empty();
  EXPECT_EQ(rows, 6);
  auto json = client->Get("/admin/api/export?format=json", auth);
  const auto j = Body(json);
  ASSERT_EQ(j.size(), 6u);
  for (const auto& row : j) {
    EXPECT_EQ(row.size(), kExportColumns.size());
    EXPECT_EQ(row["worker_id"], "lab-5");
    EXPECT_EQ(row["recruitment"], "lab");
    EXPECT_EQ(row["chose_gt"], 1);
    EXPECT_TRUE(row["answered_at"].get<std::string>().back() == 'Z');
    if (row["kind"] == "trial") {
      EXPECT_EQ(row["gt_hfov_deg"], 60.0);
      EXPECT_EQ(row["object"].is_string(), true);
    }
  }
}

TEST_F(ServerApi, FeedbackOnlyAfterTheHitAndStoredVerbatim) {
  const std::string hit = LabSession("lab-6")["hit"]["hit_id"];
  ExpectError(Post("/api/feedback", nlohmann::json{{"hit_id", hit}, {"secret", fixture->SecretOfHit(hit)}, {"text", "hi"}}), 409, "once the HIT is finished");
  fixture->AnswerAll(hit);
  const std::string text = "<img src=x onerror=alert(1)> & \"quotes\"";
  EXPECT_EQ(Post("/api/feedback", nlohmann::json{{"hit_id", hit}, {"secret", fixture->SecretOfHit(hit)}, {"text", text}})->status, 200);
  ExpectError(Post("/api/feedback", nlohmann::json{{"hit_id", hit}, {"secret", fixture->SecretOfHit(hit)}, {"text", std::string(3000, 'x')}}), 400, "longer than");
  EXPECT_EQ(fixture->store->AdminSummary()["participants"][0]["feedback"], text);
}

class RateLimitedServerApi : public ServerApi {
 protected:
  void SetUp() override {
    auto c = ApiConfig();
    c.rate_ip_per_second = 0.01, c.rate_ip_burst = 3;
    Start(c);
  }
};

TEST_F(RateLimitedServerApi, TooManyRequestsFromOneAddressGet429) {
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Post("/api/session", nlohmann::json{{"recruitment", "lab"}, {"participant", "r" + std::to_string(i)}})->status, 200);
  ExpectError(Post("/api/session", nlohmann::json{{"recruitment", "lab"}, {"participant", "r9"}}), 429, "too many requests");
  EXPECT_EQ(client->Get("/api/config")->status, 200) << "reads are not limited";
}

}  // namespace
}  // namespace percal::study_server::testing
