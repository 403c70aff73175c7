#include "study_server/answers_export.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "storage/answers_export_columns.h"
#include "study_server/schema.h"

namespace percal::study_server {

ExportFormat ParseExportFormat(const std::string& name) {
  if (name == "csv") return ExportFormat::kCsv;
  if (name == "json") return ExportFormat::kJson;
  throw std::invalid_argument("unknown export format '" + name + "' (csv or json)");
}

namespace {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string NumberText(const Statement& s, int c) {
  if (s.ColumnType(c) == SQLITE_INTEGER) return std::to_string(s.Int(c));
  return nlohmann::json(s.Double(c)).dump();  // shortest round-trip text
}

}  // namespace

void ExportAnswers(Database& db, ExportFormat format, std::ostream& out) {
  Statement q(db, "SELECT " + storage::AnswersExportColumnList() + " FROM answers_export ORDER BY answer_id");
  if (format == ExportFormat::kCsv) {
    for (int c = 0; c < q.ColumnCount(); ++c) out << (c ? "," : "") << q.ColumnName(c);
    out << "\n";
    while (q.Step()) {
      for (int c = 0; c < q.ColumnCount(); ++c) {
        if (c) out << ",";
        const int t = q.ColumnType(c);
        if (t == SQLITE_INTEGER || t == SQLITE_FLOAT) out << NumberText(q, c);
        else if (t != SQLITE_NULL) out << CsvField(q.Text(c));
      }
      out << "\n";
    }
    return;
  }
  out << "[";
  bool first = true;
  while (q.Step()) {
    nlohmann::json row = nlohmann::json::object();
    for (int c = 0; c < q.ColumnCount(); ++c) {
      switch (q.ColumnType(c)) {
        case SQLITE_NULL: row[q.ColumnName(c)] = nullptr; break;
        case SQLITE_INTEGER: row[q.ColumnName(c)] = q.Int(c); break;
        case SQLITE_FLOAT: row[q.ColumnName(c)] = q.Double(c); break;
        default: row[q.ColumnName(c)] = q.Text(c);
      }
    }
    out << (first ? "\n" : ",\n") << row.dump();
    first = false;
  }
  out << "\n]\n";
}

void ExportAnswersToFile(const std::string& db_path, ExportFormat format, const std::string& out_path) {
  if (!std::filesystem::is_regular_file(db_path)) throw std::invalid_argument("no study database at '" + db_path + "'");
  Database db(db_path);
  const int version = SchemaVersion(db);
  if (version != kSchemaVersion)
    throw std::invalid_argument("'" + db_path + "' has schema version " + std::to_string(version) + "; run `percal serve` on it once to migrate (this percal writes " + std::to_string(kSchemaVersion) + ")");
  common::WriteFileAtomically(out_path, [&](std::ostream& out) { ExportAnswers(db, format, out); });
}

}  // namespace percal::study_server
