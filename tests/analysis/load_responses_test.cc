#include "analysis/load_responses.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "analysis_test_util.h"
#include "storage/answers_export_columns.h"
#include "storage/study_schema_version.h"
#include "simulation/simulated_export.h"

namespace percal::analysis {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) { return FreshTestDir(name); }
ResponseTable Small() { return SmallStudy(60, 5, 20, 1); }

void ExpectSameAnswers(const ResponseTable& a, const ResponseTable& b) {
  ASSERT_EQ(a.answers.size(), b.answers.size());
  ASSERT_EQ(a.stimuli.size(), b.stimuli.size());
  for (size_t i = 0; i < a.answers.size(); ++i) {
    const auto &x = a.answers[i], &y = b.answers[i];
    EXPECT_EQ(a.participant_ids[x.participant], b.participant_ids[y.participant]);
    EXPECT_EQ(a.hit_ids[x.hit], b.hit_ids[y.hit]);
    EXPECT_EQ(x.chose_gt, y.chose_gt);
    EXPECT_EQ(x.flagged, y.flagged);
    EXPECT_EQ(x.participant_rejected, y.participant_rejected);
    const auto &s = a.stimuli[x.stimulus], &t = b.stimuli[y.stimulus];
    EXPECT_EQ(s.id, t.id);
    EXPECT_EQ(s.perturbed_mask, t.perturbed_mask);
    EXPECT_EQ(s.kind, t.kind);
    for (int p = 0; p < 4; ++p) EXPECT_DOUBLE_EQ(s.error[p], t.error[p]);
    EXPECT_DOUBLE_EQ(s.gt_value[2], t.gt_value[2]);
    EXPECT_EQ(s.indoor, t.indoor);
  }
}

TEST(LoadResponses, CsvRoundTrip) {
  const ResponseTable t = Small();
  const fs::path path = TempDir("csv") / "export.csv";
  simulation::WriteAnswersCsv(t, path);
  ExpectSameAnswers(t, LoadResponsesFromCsv(path));
}

// Megabytes of answers: records across many refills of the reader's 256 KB buffer, and a first
// row ten times longer than the others, so that the answer table outgrows the reserve that
// the first row's length sizes.
TEST(LoadResponses, CsvAcrossBuffersAndBeyondTheReserve) {
  ResponseTable t = SmallStudy(2000, 5, 20, 3);
  t.stimuli[t.answers[0].stimulus].object = std::string(3000, 'o');
  const fs::path path = TempDir("csv_large") / "export.csv";
  simulation::WriteAnswersCsv(t, path);
  ASSERT_GT(fs::file_size(path), 12u * 256 * 1024);
  const ResponseTable back = LoadResponsesFromCsv(path);
  ExpectSameAnswers(t, back);
  EXPECT_EQ(back.stimuli[back.answers[0].stimulus].object, std::string(3000, 'o'));
}

TEST(LoadResponses, DatabaseRoundTripAndSimulatedFlag) {
  const ResponseTable t = Small();
  const fs::path path = TempDir("db") / "study.sqlite";
  simulation::WriteAnswersDatabase(t, path);
  const ResponseTable back = LoadResponsesFromDatabase(path);
  ExpectSameAnswers(t, back);
  EXPECT_TRUE(back.simulated);
}

TEST(LoadResponses, QuotedFieldsAndCrLf) {
  const fs::path path = TempDir("quoted") / "export.csv";
  std::string header;
  for (const auto& c : RequiredAnswerColumns())
    header += (header.empty() ? "" : ",") + c + (c == "response_ms" ? ",flagged,participant_rejected" : "");  // optional ones
  std::ofstream(path) << header << "\r\n"
                      << "p1,h1,s1,trial,exp1,1,1200,0,0,0.1,2,60,0.2,0,10,0,0,roll,\"cone, red\",0.3,0.5,built,0,100,\"a \"\"b\"\".exr\"\r\n";
  const ResponseTable t = LoadResponsesFromCsv(path);
  ASSERT_EQ(t.answers.size(), 1u);
  EXPECT_EQ(t.stimuli[0].object, "cone, red");
  EXPECT_EQ(t.stimuli[0].panorama, "a \"b\".exr");
  EXPECT_EQ(t.stimuli[0].SingleParameter(), 1);
  EXPECT_DOUBLE_EQ(t.stimuli[0].error[1], 10);
  EXPECT_TRUE(t.server_flags);
}

TEST(LoadResponses, WithoutServerFlagsTheTableSaysSoAndTimesAreRead) {
  const fs::path path = TempDir("noflags") / "export.csv";
  std::string header;
  for (const auto& c : RequiredAnswerColumns()) header += (header.empty() ? "" : ",") + c;
  std::ofstream(path) << header << ",answered_at\n"
                      << "p1,h1,s1,trial,exp1,1,1200,0.1,2,60,0.2,0,10,0,0,roll,cone,0.3,0.5,built,0,100,a.exr,2026-12-13T12:00:01.500Z\n"
                      << "p1,h1,s2,sentinel,sentinel,0,900,,,,,,,,,,cone,0.3,0.5,built,0,100,a.exr,1797163202000\n";
  const ResponseTable t = LoadResponsesFromCsv(path);
  ASSERT_EQ(t.answers.size(), 2u);
  EXPECT_FALSE(t.server_flags);
  EXPECT_DOUBLE_EQ(t.answers[0].answered_at_ms, 1797163201500.0);  // 2026-12-13T12:00:01.5Z, ms since the epoch
  EXPECT_DOUBLE_EQ(t.answers[1].answered_at_ms, 1797163202000.0);
  std::ofstream(path) << header << ",flagged\n";
  try {
    LoadResponsesFromCsv(path.string());
    ADD_FAILURE() << "flagged without participant_rejected was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("give both columns flagged and participant_rejected"), std::string::npos) << e.what();
  }
}

TEST(LoadResponses, TimeStampFormsAgree) {
  // The server's exact form goes through a hand parser, other forms through the lenient one:
  // both must give the same instant.
  const fs::path path = TempDir("times") / "export.csv";
  std::string header;
  for (const auto& c : RequiredAnswerColumns()) header += (header.empty() ? "" : ",") + c;
  const std::string rest = ",trial,exp1,1,1200,0.1,2,60,0.2,0,10,0,0,roll,cone,0.3,0.5,built,0,100,a.exr,";
  const std::vector<std::pair<std::string, double>> times = {
      {"2026-12-13T12:00:01.500Z", 1797163201500.0}, {"2026-12-13T12:00:01.5", 1797163201500.0},
      {"2026-12-13T12:00:01Z", 1797163201000.0},     {"2026-12-13T12:00:01", 1797163201000.0},
      {"2026-12-13T12:00:01.123456Z", 1797163201123.456}, {"2026-12-13T12:00:01.500+00:00", 1797163201500.0},
      {"1970-01-01T00:00:00.000Z", 0.0},             {"2000-02-29T23:59:59.999Z", 951868799999.0}};
  std::ofstream out(path);
  out << header << ",answered_at\n";
  for (size_t k = 0; k < times.size(); ++k) out << "p1,h1,s" << k << rest << times[k].first << "\n";
  out.close();
  const ResponseTable t = LoadResponsesFromCsv(path.string());
  ASSERT_EQ(t.answers.size(), times.size());
  for (size_t k = 0; k < times.size(); ++k)
    EXPECT_NEAR(t.answers[k].answered_at_ms, times[k].second, 1e-3) << times[k].first;
  std::ofstream(path) << header << ",answered_at\n" << "p1,h1,s1" << rest << "2026-12-13T12:0x:01Z\n";
  try {
    LoadResponsesFromCsv(path.string());
    ADD_FAILURE() << "a malformed time was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 1, column answered_at"), std::string::npos) << e.what();
  }
}

TEST(LoadResponses, ManyIdsShortAndLongKeepFirstAppearanceOrder) {
  // Stimulus ids up to and beyond the id index's inline key length, thousands of them (the
  // index grows several times), answers interleaved: every answer must map to its own id.
  const fs::path path = TempDir("many_ids") / "export.csv";
  std::string header;
  for (const auto& c : RequiredAnswerColumns()) header += (header.empty() ? "" : ",") + c;
  const std::string rest = ",trial,exp1,1,1200,0.1,2,60,0.2,0,10,0,0,roll,cone,0.3,0.5,built,0,100,a.exr\n";
  auto id = [](int k) { return std::string(static_cast<size_t>(k % 40), 'x') + std::to_string(k); };
  const int kStimuli = 5000;
  std::ofstream out(path);
  out << header << "\n";
  std::vector<int> order;
  for (int pass = 0; pass < 3; ++pass)
    for (int k = 0; k < kStimuli; ++k) {
      const int s = pass == 1 ? kStimuli - 1 - k : k;
      out << "p" << (s % 7) << ",h" << pass << "," << id(s) << rest;
      order.push_back(s);
    }
  out.close();
  const ResponseTable t = LoadResponsesFromCsv(path.string());
  ASSERT_EQ(t.answers.size(), order.size());
  ASSERT_EQ(t.stimuli.size(), static_cast<size_t>(kStimuli));
  for (int k = 0; k < kStimuli; ++k) ASSERT_EQ(t.stimuli[k].id, id(k));
  for (size_t a = 0; a < order.size(); ++a) ASSERT_EQ(t.stimuli[t.answers[a].stimulus].id, id(order[a])) << "answer " << a;
  EXPECT_EQ(t.participant_ids.size(), 7u);
}

void ExpectInputError(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(LoadResponses, BadInputGivesClearErrors) {
  const fs::path dir = TempDir("bad");
  ExpectInputError([&] { LoadResponsesFromCsv(dir / "nope.csv"); }, "cannot open");
  ExpectInputError([&] { LoadResponsesFromDatabase(dir / "nope.sqlite"); }, "cannot open");

  std::ofstream(dir / "garbage.sqlite") << std::string(4096, 'x');
  ExpectInputError([&] { LoadResponsesFromDatabase(dir / "garbage.sqlite"); }, "not a SQLite database");

  const std::string newer = std::to_string(storage::kStudySchemaVersion + 1);  // a schema this percal does not know
  simulation::WriteAnswersDatabase(Small(), dir / "newer.sqlite", newer);
  ExpectInputError([&] { LoadResponsesFromDatabase(dir / "newer.sqlite"); }, "schema version " + newer);

  std::ofstream(dir / "columns.csv") << "participant_id,hit_id,stimulus_id\np,h,s\n";
  ExpectInputError([&] { LoadResponsesFromCsv(dir / "columns.csv"); }, "missing column(s) kind, experiment");

  std::ofstream(dir / "empty.csv") << "";
  ExpectInputError([&] { LoadResponsesFromCsv(dir / "empty.csv"); }, "empty file");

  // A valid file with one bad value in row 3.
  simulation::WriteAnswersCsv(Small(), dir / "value.csv");
  std::ifstream in(dir / "value.csv");
  std::string text((std::istreambuf_iterator<char>(in)), {}), line;
  size_t at = 0;
  for (int i = 0; i < 3; ++i) at = text.find('\n', at) + 1;  // start of data row 3
  const size_t comma = [&] {  // the chose_gt field is the 13th
    size_t c = at;
    for (int i = 0; i < 12; ++i) c = text.find(',', c) + 1;
    return c;
  }();
  text.replace(comma, 1, "7");
  std::ofstream(dir / "value.csv") << text;
  ExpectInputError([&] { LoadResponsesFromCsv(dir / "value.csv"); }, "row 3, column chose_gt: expected 0 or 1");
}

TEST(LoadResponses, ManifestGivesImageWidthsAndCountsUnknownStimuli) {
  ResponseTable t = Small();
  const fs::path dir = TempDir("manifest");
  {
    std::ofstream out(dir / "manifest.jsonl");
    for (size_t i = 1; i < t.stimuli.size(); ++i)
      out << nlohmann::json{{"id", t.stimuli[i].id}, {"gt_camera", {{"width", 640}}}}.dump() << "\n";
  }
  EXPECT_EQ(AttachStimulusManifest(t, dir.string()), 1);
  EXPECT_EQ(t.stimuli[1].image_width, 640);
  ExpectInputError([&] { AttachStimulusManifest(t, (dir / "missing").string()); }, "cannot open");
}

// The analysis reads the server's export: every column it requires is one the export writes.
TEST(LoadResponses, RequiredColumnsAreExportColumns) {
  const auto& exported = storage::kAnswersExportColumns;
  for (const auto& c : RequiredAnswerColumns())
    EXPECT_NE(std::find(exported.begin(), exported.end(), c), exported.end()) << c;
}

}  // namespace
}  // namespace percal::analysis
