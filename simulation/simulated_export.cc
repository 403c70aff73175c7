#include "simulation/simulated_export.h"

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"
#include "common/utc_time.h"
#include "measure/measure_model.h"
#include "storage/answers_export_columns.h"
#include "storage/sqlite_database.h"

namespace percal::simulation {

using analysis::AnswerRecord;
using analysis::Parameter;
using analysis::ResponseTable;
using analysis::StimulusInfo;

namespace {

void AppendNumber(std::string& out, double x) {
  if (!std::isfinite(x)) return;  // empty field
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

std::string PerturbedNames(const StimulusInfo& s) {
  std::string out;
  for (Parameter p : measure::kAllParameters)
    if (s.Perturbs(p)) out += (out.empty() ? "" : ";") + std::string(measure::ParameterName(p));
  return out;
}

// The export's columns (storage/answers_export_columns.h); the server's own timing
// (server_response_ms) is not simulated, so the simulated export leaves it out.
constexpr auto& kExportColumns = storage::kAnswersExportColumns;
constexpr int kExportColumnCount = static_cast<int>(kExportColumns.size());

std::string IsoTime(double ms) { return std::isfinite(ms) ? common::IsoUtcMillis(std::llround(ms)) : ""; }

// The export's fields for one answer, in kExportColumns order. Pitch in degrees is not part
// of the simulation (the analysis reads the horizon midpoint), so those fields stay empty.
std::vector<std::string> ExportFields(const ResponseTable& t, size_t i) {
  const AnswerRecord& a = t.answers[i];
  const StimulusInfo& s = t.stimuli[a.stimulus];
  auto num = [](double x) {
    std::string out;
    AppendNumber(out, x);
    return out;
  };
  const bool gt_left = (i % 2) == 0;
  const std::string chosen = (a.chose_gt != 0) == gt_left ? "left" : "right";
  return {std::to_string(i + 1), "c" + std::to_string(i + 1), t.participant_ids[a.participant], "lab",
          "w-" + t.participant_ids[a.participant], t.hit_ids[a.hit], s.id, std::string(common::ToString(s.kind)), s.experiment, std::to_string(i % 100),
          gt_left ? "left" : "right", chosen, std::to_string(a.chose_gt), num(a.response_ms), IsoTime(a.answered_at_ms),
          std::to_string(a.flagged), a.flagged ? "too_fast" : "", std::to_string(a.participant_rejected), "",
          num(s.gt_value[1]), num(s.gt_value[2]), num(s.gt_value[3]), num(s.gt_value[0]), "", num(s.error[1]),
          num(s.error[2]), num(s.error[3]), num(s.error[0]), PerturbedNames(s), s.object, num(s.object_height_fraction),
          num(s.mean_brightness), s.scene_type, s.indoor < 0 ? "" : std::to_string(s.indoor), num(s.insertion_x),
          "200", s.panorama, /*server_response_ms=*/""};
}

// Whether column c is written: without server flags an export has no verdict columns.
bool Written(const ResponseTable& t, int c) {
  const std::string_view name = kExportColumns[c];
  if (name == "server_response_ms") return false;
  return t.server_flags || (name != "flagged" && name != "flag_reasons" && name != "participant_rejected");
}

void CsvField(std::string& out, const std::string& f) {
  if (f.find_first_of(",\"\n") == std::string::npos) {
    out += f;
    return;
  }
  out += '"';
  for (char c : f) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  out += '"';
}

// Writes the database at `tmp` (a fresh name: WriteAnswersDatabase moves it into place).
// Every SQLite result is checked (storage::SqliteError), so a failed write never looks done.
void WriteAnswersDatabaseAt(const ResponseTable& t, const std::string& tmp, const std::string& schema_version) {
  storage::Database db(tmp);
  db.Exec("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT)");
  storage::Statement meta(db, "INSERT INTO meta VALUES(?, ?)");
  meta.Bind(1, "schema_version").Bind(2, schema_version).Run();
  if (t.simulated) meta.Bind(1, "simulated").Bind(2, "1").Run();
  std::string create = "CREATE TABLE answers_export(", insert = "INSERT INTO answers_export VALUES(";
  std::vector<int> columns;
  for (int c = 0; c < kExportColumnCount; ++c)
    if (Written(t, c)) {
      create += std::string(columns.empty() ? "" : ",") + std::string(kExportColumns[c]);
      insert += columns.empty() ? "?" : ",?";
      columns.push_back(c);
    }
  db.Exec(create + ")");
  storage::Transaction transaction(db);
  storage::Statement st(db, insert + ")");
  for (size_t i = 0; i < t.answers.size(); ++i) {
    const auto fields = ExportFields(t, i);
    for (size_t k = 0; k < columns.size(); ++k) {
      const std::string& f = fields[columns[k]];
      if (f.empty()) st.BindNull(static_cast<int>(k) + 1);
      else st.Bind(static_cast<int>(k) + 1, f);
    }
    st.Run();
  }
  transaction.Commit();
}

}  // namespace

void WriteAnswersCsv(const ResponseTable& t, const std::string& path) {
  common::WriteFileAtomically(path, [&](std::ostream& out) {
    std::string buf;
    bool first = true;
    for (int c = 0; c < kExportColumnCount; ++c)
      if (Written(t, c)) buf += std::string(first ? "" : ",") + std::string(kExportColumns[c]), first = false;
    buf += '\n';
    for (size_t i = 0; i < t.answers.size(); ++i) {
      const auto fields = ExportFields(t, i);
      first = true;
      for (size_t c = 0; c < fields.size(); ++c) {
        if (!Written(t, static_cast<int>(c))) continue;
        if (!first) buf += ',';
        first = false;
        CsvField(buf, fields[c]);
      }
      buf += '\n';
      if (buf.size() > (1 << 20)) out.write(buf.data(), static_cast<std::streamsize>(buf.size())), buf.clear();
    }
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  });
}

void WriteAnswersDatabase(const ResponseTable& t, const std::string& path, const std::string& schema_version) {
  common::WriteAtomically(path, [&](const std::string& tmp) { WriteAnswersDatabaseAt(t, tmp, schema_version); });
}

}  // namespace percal::simulation
