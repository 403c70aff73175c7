#include "analysis/load_responses.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "analysis/csv_table.h"
#include "common/stimulus_manifest.h"
#include "storage/sqlite_database.h"
#include "analysis/response_table_builder.h"

namespace percal::analysis {

namespace {

std::string MetaValue(storage::Database& db, const std::string& key) {
  storage::Statement st(db, "SELECT value FROM meta WHERE key = ?");
  st.Bind(1, key);
  return st.Step() ? st.Text(0) : "";
}

ResponseTable ReadStudyDatabase(const std::string& path) {
  storage::Database db(path, storage::Database::Mode::kReadOnly);
  const std::string version = MetaValue(db, "schema_version");
  if (version.empty()) throw InputError(path + ": meta.schema_version is missing: not a percal study database");
  const auto& known = kSupportedSchemaVersions;
  if (std::find(known.begin(), known.end(), version) == known.end())
    throw InputError(path + ": schema version " + version + ", this percal reads versions " + known.front() + " to " + known.back() +
                     " (export with the matching percal, or upgrade)");
  const std::string simulated = MetaValue(db, "simulated");

  storage::Statement st(db, "SELECT * FROM answers_export");
  const int n = st.ColumnCount();
  std::vector<std::string> header;
  for (int i = 0; i < n; ++i) header.push_back(st.ColumnName(i));
  ResponseTableBuilder builder(header, path);
  std::vector<std::string_view> fields(n);
  size_t row = 0;
  while (st.Step()) {
    for (int i = 0; i < n; ++i) fields[i] = st.TextView(i);
    builder.AddRow(fields, ++row);
  }
  ResponseTable table = builder.Finish();
  table.simulated = simulated == "1" || simulated == "true";
  return table;
}

}  // namespace

ResponseTable LoadResponsesFromCsv(const std::string& path) {
  CsvReader csv(path);
  ResponseTableBuilder builder(csv.header(), path);
  const size_t header_end = csv.offset();
  if (!csv.Next()) return builder.Finish();
  // Rows are of similar length: the first one sizes the answer table (10 % spare).
  const size_t first = std::max<size_t>(1, csv.offset() - header_end);
  builder.Reserve((csv.file_bytes() - header_end) / first * 11 / 10 + 16);
  const int stimulus_column = builder.stimulus_column();
  do {
    builder.PrefetchStimulus(csv.PeekNextField(stimulus_column));
    builder.AddRow(csv.fields(), csv.row());
  } while (csv.Next());
  return builder.Finish();
}

ResponseTable LoadResponsesFromDatabase(const std::string& path) {
  try {
    return ReadStudyDatabase(path);
  } catch (const storage::SqliteError& e) {
    if (e.code == SQLITE_CANTOPEN) throw InputError(path + ": cannot open the study database (" + e.what() + ")");
    if (e.code == SQLITE_NOTADB || e.code == SQLITE_CORRUPT)
      throw InputError(path + ": not a SQLite database, or a corrupt one (" + e.what() + ")");
    throw InputError(path + ": not a percal study database: " + e.what());
  }
}

int AttachStimulusManifest(ResponseTable& table, const std::string& dir) {
  std::unordered_map<std::string, double> width;
  try {
    for (const auto& entry : common::ReadStimulusManifest(common::ManifestPathOfSet(dir))) {
      double w = std::nan("");
      const auto gt = entry.record.find("gt_camera");
      if (gt != entry.record.end() && gt->is_object() && gt->contains("width")) {
        if (!gt->at("width").is_number()) throw InputError(entry.where + ": gt_camera.width is not a number");
        w = gt->at("width").get<double>();
      }
      width[entry.id] = w;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  int unknown = 0;
  for (auto& s : table.stimuli) {
    const auto it = width.find(s.id);
    if (it == width.end()) ++unknown;
    else s.image_width = it->second;
  }
  return unknown;
}

}  // namespace percal::analysis
