#include "analysis/load_responses.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_map>

#include "analysis/csv_table.h"
#include "analysis/response_table_builder.h"

namespace percal::analysis {

namespace {

struct SqliteCloser {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StatementFinalizer {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Database = std::unique_ptr<sqlite3, SqliteCloser>;
using Statement = std::unique_ptr<sqlite3_stmt, StatementFinalizer>;

Statement Prepare(sqlite3* db, const std::string& sql, const std::string& path) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) {
    const int code = sqlite3_errcode(db);
    Statement guard(raw);
    if (code == SQLITE_NOTADB || code == SQLITE_CORRUPT)
      throw InputError(path + ": not a SQLite database, or a corrupt one (" + sqlite3_errmsg(db) + ")");
    throw InputError(path + ": not a percal study database: " + sqlite3_errmsg(db));
  }
  return Statement(raw);
}

std::string MetaValue(sqlite3* db, const std::string& key, const std::string& path) {
  Statement st = Prepare(db, "SELECT value FROM meta WHERE key = ?", path);
  sqlite3_bind_text(st.get(), 1, key.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st.get());
  if (rc == SQLITE_ROW) {
    const auto* text = sqlite3_column_text(st.get(), 0);
    return text ? reinterpret_cast<const char*>(text) : "";
  }
  if (rc != SQLITE_DONE) throw InputError(path + ": reading meta: " + sqlite3_errmsg(db));
  return "";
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
  do builder.AddRow(csv.fields(), csv.row());
  while (csv.Next());
  return builder.Finish();
}

ResponseTable LoadResponsesFromDatabase(const std::string& path) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Database db(raw);
  if (rc != SQLITE_OK) throw InputError(path + ": cannot open the study database (" + sqlite3_errstr(rc) + ")");
  const std::string version = MetaValue(db.get(), "schema_version", path);
  if (version.empty()) throw InputError(path + ": meta.schema_version is missing: not a percal study database");
  const auto& known = kSupportedSchemaVersions;
  if (std::find(known.begin(), known.end(), version) == known.end())
    throw InputError(path + ": schema version " + version + ", this percal reads versions " + known.front() + " to " + known.back() +
                     " (export with the matching percal, or upgrade)");
  const std::string simulated = MetaValue(db.get(), "simulated", path);

  Statement st = Prepare(db.get(), "SELECT * FROM answers_export", path);
  const int n = sqlite3_column_count(st.get());
  std::vector<std::string> header;
  for (int i = 0; i < n; ++i) header.emplace_back(sqlite3_column_name(st.get(), i));
  ResponseTableBuilder builder(header, path);
  std::vector<std::string_view> fields(n);
  size_t row = 0;
  int step;
  while ((step = sqlite3_step(st.get())) == SQLITE_ROW) {
    for (int i = 0; i < n; ++i) {
      const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(st.get(), i));
      fields[i] = text ? std::string_view(text, sqlite3_column_bytes(st.get(), i)) : std::string_view();
    }
    builder.AddRow(fields, ++row);
  }
  if (step != SQLITE_DONE) throw InputError(path + ": reading answers_export: " + sqlite3_errmsg(db.get()));
  ResponseTable table = builder.Finish();
  table.simulated = simulated == "1" || simulated == "true";
  return table;
}

int AttachStimulusManifest(ResponseTable& table, const std::string& dir) {
  const std::string path = dir + "/manifest.jsonl";
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the stimulus manifest");
  std::unordered_map<std::string, double> width;
  std::string line;
  for (size_t row = 1; std::getline(in, line); ++row) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ": line " + std::to_string(row) + ": " + e.what());
    }
    if (!j.contains("id")) throw InputError(path + ": line " + std::to_string(row) + ": no \"id\"");
    double w = std::nan("");
    if (j.contains("gt_camera") && j["gt_camera"].contains("width")) w = j["gt_camera"]["width"].get<double>();
    width[j["id"].get<std::string>()] = w;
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
