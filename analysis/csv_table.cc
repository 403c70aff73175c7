#include "analysis/csv_table.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fast_float/fast_float.h>
#include <limits>

#include "analysis/load_responses.h"  // InputError

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace percal::analysis {

namespace {

constexpr size_t kPrefetchAhead = 2048;  // bytes: a few records (an export row is about 300)

// Splits the record at `p` into `out` when it has no quote and ends with LF, CRLF or the end of
// the file (the common case), in one pass that finds the commas and the record's end together:
// SSE2 compares 16 bytes at a time, the tail goes byte by byte. Returns the first byte after
// the record, or null when it met a quote or a lone CR (the general path then redoes it).
const char* SplitUnquoted(const char* p, const char* end, std::vector<std::string_view>& out) {
  const char* field = p;
  // `stop` is the first LF, CR or quote at or after the last field's start, or `end`.
  auto finish = [&](const char* stop) -> const char* {
    if (stop == end) {
      out.emplace_back(field, static_cast<size_t>(stop - field));
      return end;
    }
    if (*stop == '"') return nullptr;
    if (*stop == '\r' && (stop + 1 == end || stop[1] != '\n')) return nullptr;
    out.emplace_back(field, static_cast<size_t>(stop - field));
    return stop + (*stop == '\r' ? 2 : 1);
  };
#if defined(__SSE2__)
  const __m128i comma = _mm_set1_epi8(','), lf = _mm_set1_epi8('\n'), cr = _mm_set1_epi8('\r'), quote = _mm_set1_epi8('"');
  for (; end - p >= 16; p += 16) {
    const __m128i chunk = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    unsigned commas = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(chunk, comma)));
    const __m128i special = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi8(chunk, lf), _mm_cmpeq_epi8(chunk, cr)),
                                         _mm_cmpeq_epi8(chunk, quote));
    const unsigned stops = static_cast<unsigned>(_mm_movemask_epi8(special));
    if (stops) commas &= (1u << __builtin_ctz(stops)) - 1;  // only the commas before the stop
    while (commas) {
      const char* c = p + __builtin_ctz(commas);
      out.emplace_back(field, static_cast<size_t>(c - field));
      field = c + 1;
      commas &= commas - 1;
    }
    if (stops) return finish(p + __builtin_ctz(stops));
  }
#endif
  for (; p < end; ++p) {
    const char c = *p;
    if (c == '\n' || c == '\r' || c == '"') break;
    if (c == ',') {
      out.emplace_back(field, static_cast<size_t>(p - field));
      field = p + 1;
    }
  }
  return finish(p);
}

}  // namespace

bool ParseDouble(std::string_view text, double* value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto result = fast_float::from_chars(text.data(), end, *value);
  return result.ec == std::errc() && result.ptr == end;
}

CsvReader::CsvReader(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw InputError(path + ": cannot open the CSV file (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(path + ": not a regular file");
  }
  size_ = static_cast<size_t>(st.st_size);
  if (size_ > 0) {
    // MAP_POPULATE: the whole file is read anyway; mapping it in one go saves a page fault per 4 KB.
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      throw InputError(path + ": cannot map the CSV file (" + std::strerror(errno) + ")");
    }
    ::madvise(p, size_, MADV_SEQUENTIAL);
    data_ = static_cast<const char*>(p);
  }
  ::close(fd);
  // No destructor runs when the constructor throws: release the mapping here.
  auto unmap = [this] {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
    data_ = nullptr;
  };
  bool has_header = false;
  try {
    has_header = SplitRecord();
  } catch (...) {
    unmap();
    throw;
  }
  if (!has_header) {
    unmap();
    throw InputError(path + ": empty file (no header row)");
  }
  header_.assign(fields_.begin(), fields_.end());
}

CsvReader::~CsvReader() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
  data_ = nullptr;
}

int CsvReader::Column(std::string_view name) const {
  for (size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return static_cast<int>(i);
  return -1;
}

bool CsvReader::Next() {
  while (true) {
    ++row_;
    if (!SplitRecord()) return false;
    if (fields_.size() == 1 && fields_[0].empty()) continue;  // a blank line
    if (fields_.size() != header_.size())
      throw InputError(path_ + ": row " + std::to_string(row_) + " has " + std::to_string(fields_.size()) +
                       " fields, the header " + std::to_string(header_.size()));
    return true;
  }
}

double CsvReader::Number(int column) const {
  const std::string_view v = fields_[column];
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double x = 0;
  if (!ParseDouble(v, &x))
    throw InputError(path_ + ": row " + std::to_string(row_) + ", column " + header_[column] + ": not a number (got '" +
                     std::string(v.substr(0, 40)) + "')");
  return x;
}

bool CsvReader::SplitRecord() {
  fields_.clear();
  if (pos_ >= size_) return false;
  if (const char* next = SplitUnquoted(data_ + pos_, data_ + size_, fields_)) {
    // The mapped file comes from memory, not the caches, and the hardware prefetcher stops at
    // page boundaries: ask for the bytes kPrefetchAhead beyond this record (as many as it had).
    for (size_t at = pos_ + kPrefetchAhead; at < static_cast<size_t>(next - data_) + kPrefetchAhead && at < size_; at += 64)
      __builtin_prefetch(data_ + at);
    pos_ = static_cast<size_t>(next - data_);
    return true;
  }
  fields_.clear();
  SplitQuotedRecord();
  return true;
}

void CsvReader::SplitQuotedRecord() {
  size_t used_scratch = 0;
  while (true) {
    if (pos_ < size_ && data_[pos_] == '"') {
      if (used_scratch == scratch_.size()) scratch_.emplace_back();
      std::string& out = scratch_[used_scratch++];
      out.clear();
      ++pos_;
      while (true) {
        if (pos_ >= size_) throw InputError(path_ + ": row " + std::to_string(row_) + ": unterminated quoted field");
        const char c = data_[pos_];
        if (c == '"') {
          if (pos_ + 1 < size_ && data_[pos_ + 1] == '"') {
            out += '"';
            pos_ += 2;
            continue;
          }
          ++pos_;
          break;
        }
        out += c;
        ++pos_;
      }
      fields_.emplace_back(out);
      if (pos_ < size_ && data_[pos_] != ',' && data_[pos_] != '\n' && data_[pos_] != '\r')
        throw InputError(path_ + ": row " + std::to_string(row_) + ": text after a closing quote");
    } else {
      const size_t start = pos_;
      while (pos_ < size_ && data_[pos_] != ',' && data_[pos_] != '\n' && data_[pos_] != '\r') ++pos_;
      fields_.emplace_back(data_ + start, pos_ - start);
    }
    if (pos_ >= size_) return;
    if (data_[pos_] == ',') {
      ++pos_;
      continue;
    }
    if (data_[pos_] == '\r') ++pos_;
    if (pos_ < size_ && data_[pos_] == '\n') ++pos_;
    return;
  }
}

}  // namespace percal::analysis
