// A CSV file (RFC 4180) read record by record, columns found by name: the file is
// memory-mapped (no copy), records are split without allocating, numbers are parsed with
// fast_float (Debian's libfast-float-dev; exact round-trip, several times std::strtod).
//
//   CsvReader csv(path);                        // maps the file, reads the header row
//   const int rt = csv.Column("response_ms");   // -1 when the header has no such column
//   while (csv.Next()) {                        // false at the end; blank lines are skipped
//     std::string_view id = csv.Field(0);
//     double ms = csv.Number(rt);               // NaN for an empty field
//   }
//
// Conventions: comma-separated; the first record is the header; fields may be quoted
// ("a,b", "say ""hi""", embedded line breaks); records end with LF or CRLF. Unquoted fields
// are views into the mapped file, quoted ones into the reader's scratch space: both stay valid
// until the next call to Next(). Bad input (a missing or unreadable file, an empty file, an
// unterminated quote, a record whose field count differs from the header's, an unparsable
// number) throws InputError (load_responses.h) naming the file, the data row and the column.
#pragma once

#include <deque>
#include <string>
#include <string_view>
#include <vector>

namespace percal::analysis {

// Parses all of `text` as a double (decimal or scientific, "inf"/"nan" accepted as fast_float
// spells them); false when `text` is empty or has anything else in it.
bool ParseDouble(std::string_view text, double* value);

class CsvReader {
 public:
  explicit CsvReader(const std::string& path);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::vector<std::string>& header() const { return header_; }
  int Column(std::string_view name) const;  // position in the header, -1 when absent

  // Reads the next data record; false at the end of the file.
  bool Next();
  size_t row() const { return row_; }  // 1-based data row of the current record
  const std::vector<std::string_view>& fields() const { return fields_; }
  std::string_view Field(int column) const { return fields_[column]; }
  // The field as a number: NaN when empty, InputError naming row and column when unparsable.
  double Number(int column) const;

  const std::string& path() const { return path_; }
  size_t file_bytes() const { return size_; }
  size_t offset() const { return pos_; }  // bytes consumed so far (the header and the records read)

 private:
  bool SplitRecord();        // into fields_, from pos_; false at the end of the file
  void SplitQuotedRecord();  // the general RFC 4180 path, for records with a quote in them

  std::string path_;
  const char* data_ = nullptr;
  size_t size_ = 0;
  size_t pos_ = 0;
  size_t row_ = 0;
  std::vector<std::string> header_;
  std::vector<std::string_view> fields_;
  std::deque<std::string> scratch_;  // unescaped quoted fields (stable addresses)
};

}  // namespace percal::analysis
