#include "measure/csv_table.h"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include "common/file_contents.h"

namespace percal::measure {

std::optional<int> CsvTable::Column(const std::string& name) const {
  for (size_t k = 0; k < header.size(); ++k)
    if (header[k] == name) return static_cast<int>(k);
  return std::nullopt;
}

int CsvTable::RequireColumn(const std::string& name) const {
  if (const auto k = Column(name)) return *k;
  std::string have;
  for (const auto& h : header) have += (have.empty() ? "" : ", ") + h;
  throw std::invalid_argument(source + ": no column '" + name + "' (columns: " + have + ")");
}

CsvTable ParseCsv(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source = source;
  std::vector<std::string> row;
  std::string field;
  bool in_quotes = false, field_started = false;
  int line = 1, row_line = 1;
  size_t k = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // UTF-8 byte order mark
  auto end_row = [&] {
    row.push_back(field);
    field.clear();
    field_started = false;
    const bool blank = row.size() == 1 && row[0].empty();
    if (!blank) {
      if (table.header.empty()) {
        table.header = row;
      } else {
        if (row.size() != table.header.size())
          throw std::invalid_argument(source + ":" + std::to_string(row_line) + ": " + std::to_string(row.size()) +
                                      " fields, the header has " + std::to_string(table.header.size()));
        table.rows.push_back(row);
        table.line_of_row.push_back(row_line);
      }
    }
    row.clear();
  };
  for (; k < text.size(); ++k) {
    const char c = text[k];
    if (in_quotes) {
      if (c == '"' && k + 1 < text.size() && text[k + 1] == '"') {
        field += '"', ++k;
      } else if (c == '"') {
        in_quotes = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"' && !field_started) {
      in_quotes = field_started = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
      field_started = false;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && k + 1 < text.size() && text[k + 1] == '\n') ++k;
      end_row();
      row_line = ++line;
    } else {
      field += c;
      field_started = true;
    }
  }
  if (in_quotes) throw std::invalid_argument(source + ":" + std::to_string(row_line) + ": unbalanced double quote");
  if (!field.empty() || !row.empty()) end_row();
  if (table.header.empty()) throw std::invalid_argument(source + ": empty file (no header row)");
  return table;
}

CsvTable ReadCsv(const std::string& path) {
  return ParseCsv(common::ReadFileContents(path), path);
}

namespace {

// Decimal grammar only: [+-] digits [. digits] [e [+-] digits], or nan / inf / infinity in
// any case. strtod alone would also take hexadecimal ("0x10" -> 16) and "1e" prefixes.
bool IsDecimalNumber(const std::string& s) {
  size_t k = 0;
  if (k < s.size() && (s[k] == '+' || s[k] == '-')) ++k;
  std::string word;
  for (size_t j = k; j < s.size(); ++j) word += static_cast<char>(std::tolower(static_cast<unsigned char>(s[j])));
  if (word == "nan" || word == "inf" || word == "infinity") return true;
  size_t digits = 0;
  while (k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]))) ++k, ++digits;
  if (k < s.size() && s[k] == '.') {
    ++k;
    while (k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]))) ++k, ++digits;
  }
  if (digits == 0) return false;
  if (k < s.size() && (s[k] == 'e' || s[k] == 'E')) {
    ++k;
    if (k < s.size() && (s[k] == '+' || s[k] == '-')) ++k;
    size_t exponent_digits = 0;
    while (k < s.size() && std::isdigit(static_cast<unsigned char>(s[k]))) ++k, ++exponent_digits;
    if (exponent_digits == 0) return false;
  }
  return k == s.size();
}

}  // namespace

std::optional<double> ParseNumber(const std::string& field) {
  size_t b = field.find_first_not_of(" \t"), e = field.find_last_not_of(" \t");
  if (b == std::string::npos) return std::nullopt;
  const std::string s = field.substr(b, e - b + 1);
  if (!IsDecimalNumber(s)) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return x;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

void WriteCsvRow(std::ostream& out, const std::vector<std::string>& fields) {
  for (size_t k = 0; k < fields.size(); ++k) out << (k ? "," : "") << CsvField(fields[k]);
  out << "\n";
}

}  // namespace percal::measure
