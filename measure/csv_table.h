// A small CSV reader and writer (RFC 4180: comma-separated, double quotes escape, CRLF or LF).
// Every row must have the header's number of fields; errors name the file and line.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace percal::measure {

struct CsvTable {
  std::string source;  // file name, for messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line_of_row;  // 1-based line numbers, for messages

  // Index of a column, or empty.
  std::optional<int> Column(const std::string& name) const;
  // Index of a column; throws std::invalid_argument naming the file and the columns it has.
  int RequireColumn(const std::string& name) const;
};

// Throws std::runtime_error when the file cannot be read, std::invalid_argument when it is
// malformed (no header, unbalanced quotes, a row with the wrong number of fields).
CsvTable ReadCsv(const std::string& path);
CsvTable ParseCsv(const std::string& text, const std::string& source);

// A strict decimal number: the whole field must parse, surrounding blanks aside ("1e-3", "-0.5",
// "nan", "inf" are numbers; "", "1a", "0x10", "1e" are not).
std::optional<double> ParseNumber(const std::string& field);

// Quotes a field when needed.
std::string CsvField(const std::string& s);
void WriteCsvRow(std::ostream& out, const std::vector<std::string>& fields);

}  // namespace percal::measure
