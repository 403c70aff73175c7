// A CSV file (RFC 4180) read record by record, columns found by name: the file is read in
// blocks into one reused buffer (a quarter of a megabyte, which stays in the L2 cache), records
// are split without allocating, numbers are parsed with fast_float (Debian's
// libfast-float-dev; exact round-trip, several times std::strtod).
//
//   CsvReader csv(path);                        // opens the file, reads the header row
//   const int rt = csv.Column("response_ms");   // -1 when the header has no such column
//   while (csv.Next()) {                        // false at the end; blank lines are skipped
//     std::string_view id = csv.Field(0);
//     double ms = csv.Number(rt);               // NaN for an empty field
//   }
//
// Why a buffer and not mmap: one SSE2 pass over a memory-mapped 353 MB file cost 0.18 s CPU,
// the same pass over a 256 KB buffer filled by read() 0.02 s plus 0.03 s of kernel copy
// (analysis/README.md, the load section of 2026-12-21): every 4 KB page of the mapping is a
// TLB miss (a nested page walk in a VM) and the hardware prefetcher stops at each page, while
// the kernel copies through its own huge-page map. A file larger than memory also streams.
//
// Conventions: comma-separated; the first record is the header; fields may be quoted
// ("a,b", "say ""hi""", embedded line breaks); records end with LF, CRLF or a lone CR; the last
// one may lack its line end. Unquoted fields are views into the buffer, quoted ones into the
// reader's scratch space: both stay valid until the next call to Next(). A record longer than
// the buffer grows it. Bad input (a missing or unreadable file, an empty file, an unterminated
// quote, a record whose field count differs from the header's, an unparsable number) throws
// InputError (load_responses.h) naming the file, the data row and the column.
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
  static constexpr size_t kDefaultBufferBytes = 256 * 1024;

  // `buffer_bytes`: the read block (tests pass tiny ones to put records across refills).
  explicit CsvReader(const std::string& path, size_t buffer_bytes = kDefaultBufferBytes);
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
  // A guess at field `column` of the next record, for a prefetch: the bytes after the
  // column-th comma up to the next comma, when the record has no quote before it and is in
  // the buffer already; empty otherwise. Not checked: never use it as data.
  std::string_view PeekNextField(int column) const;

  const std::string& path() const { return path_; }
  size_t file_bytes() const { return file_bytes_; }
  size_t offset() const { return buffer_offset_ + pos_; }  // bytes consumed so far (the header and the records read)

 private:
  bool SplitRecord();  // into fields_, from pos_, refilling the buffer as needed; false at the end of the file
  // The general RFC 4180 path, for records with a quote or a lone CR: false when the record
  // runs past the bytes in the buffer and the file has more.
  bool SplitQuotedRecord();
  void Refill();  // keeps the bytes from pos_ on, reads more after them (growing a full buffer)

  std::string path_;
  int fd_ = -1;
  size_t file_bytes_ = 0;
  std::vector<char> buffer_;
  size_t filled_ = 0;         // bytes of buffer_ holding file data
  size_t pos_ = 0;            // next unread byte in buffer_
  size_t buffer_offset_ = 0;  // file offset of buffer_[0]
  bool at_eof_ = false;       // every byte of the file has been read into the buffer
  size_t row_ = 0;
  std::vector<std::string> header_;
  std::vector<std::string_view> fields_;
  std::deque<std::string> scratch_;  // unescaped quoted fields (stable addresses)
};

}  // namespace percal::analysis
