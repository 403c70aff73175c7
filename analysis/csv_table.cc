#include "analysis/csv_table.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fast_float/fast_float.h>
#include <limits>

#include "analysis/load_responses.h"  // InputError

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace percal::analysis {

namespace {

// What the fast split found at a record.
enum class Split {
  kDone,    // the record is in the fields, `next` is past it
  kQuoted,  // a quote or a lone CR: the general path must read it
  kShort,   // the buffer ends inside the record and the file has more
};

// Splits the record at `p` into `out` when it has no quote and ends with LF, CRLF or the end of
// the file (the common case), in one pass that finds the commas and the record's end together:
// SSE2 compares 16 bytes at a time, the tail goes byte by byte. `end` is the end of the bytes
// read so far, `at_eof` whether the file ends there.
Split SplitUnquoted(const char* p, const char* end, bool at_eof, std::vector<std::string_view>& out, const char** next) {
  const char* field = p;
  // `stop` is the first LF, CR or quote at or after the last field's start, or `end`.
  auto finish = [&](const char* stop) {
    if (stop == end) {
      if (!at_eof) return Split::kShort;
      out.emplace_back(field, static_cast<size_t>(stop - field));
      *next = end;
      return Split::kDone;
    }
    if (*stop == '"') return Split::kQuoted;
    if (*stop == '\r') {
      if (stop + 1 == end) return at_eof ? Split::kQuoted : Split::kShort;
      if (stop[1] != '\n') return Split::kQuoted;
    }
    out.emplace_back(field, static_cast<size_t>(stop - field));
    *next = stop + (*stop == '\r' ? 2 : 1);
    return Split::kDone;
  };
#if defined(__SSE2__)
  const __m128i comma = _mm_set1_epi8(','), lf = _mm_set1_epi8('\n'), cr = _mm_set1_epi8('\r'), quote = _mm_set1_epi8('"');
  // The commas and the stops (LF, CR, quote) of the 16 bytes at `q`, one bit per byte.
  auto masks = [&](const char* q, uint64_t* commas, uint64_t* stops) {
    const __m128i chunk = _mm_loadu_si128(reinterpret_cast<const __m128i*>(q));
    const __m128i special = _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi8(chunk, lf), _mm_cmpeq_epi8(chunk, cr)),
                                         _mm_cmpeq_epi8(chunk, quote));
    *commas = static_cast<uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(chunk, comma)));
    *stops = static_cast<uint16_t>(_mm_movemask_epi8(special));
  };
  // Adds the fields that end at the commas (bits counted from `base`) before the first stop;
  // true when there is a stop.
  auto take_fields = [&](const char* base, uint64_t commas, uint64_t stops) {
    if (stops) commas &= (uint64_t{1} << __builtin_ctzll(stops)) - 1;  // only the commas before the stop
    while (commas) {
      const char* c = base + __builtin_ctzll(commas);
      out.emplace_back(field, static_cast<size_t>(c - field));
      field = c + 1;
      commas &= commas - 1;
    }
    return stops != 0;
  };
  // 64 bytes a step (four 16-byte compares into 64-bit masks): a fifth of the branches of the
  // 16-byte loop below, which takes the tail.
  for (; end - p >= 64; p += 64) {
    uint64_t commas = 0, stops = 0;
    for (int k = 0; k < 4; ++k) {
      uint64_t c, s;
      masks(p + 16 * k, &c, &s);
      commas |= c << (16 * k), stops |= s << (16 * k);
    }
    if (take_fields(p, commas, stops)) return finish(p + __builtin_ctzll(stops));
  }
  for (; end - p >= 16; p += 16) {
    uint64_t commas, stops;
    masks(p, &commas, &stops);
    if (take_fields(p, commas, stops)) return finish(p + __builtin_ctzll(stops));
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

CsvReader::CsvReader(const std::string& path, size_t buffer_bytes) : path_(path), buffer_(std::max<size_t>(buffer_bytes, 1)) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError(path + ": cannot open the CSV file (" + std::strerror(errno) + ")");
  // No destructor runs when the constructor throws: close the file here.
  try {
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) throw InputError(path + ": not a regular file");
    file_bytes_ = static_cast<size_t>(st.st_size);
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);  // a larger read-ahead when the file is not cached
    if (!SplitRecord()) throw InputError(path + ": empty file (no header row)");
  } catch (...) {
    ::close(fd_);
    throw;
  }
  header_.assign(fields_.begin(), fields_.end());
}

CsvReader::~CsvReader() { ::close(fd_); }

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

std::string_view CsvReader::PeekNextField(int column) const {
  const char* p = buffer_.data() + pos_;
  const char* const end = buffer_.data() + filled_;
  for (int commas = 0; commas < column; ++p) {
    if (p == end || *p == '"' || *p == '\n' || *p == '\r') return {};
    if (*p == ',') ++commas;
  }
  const char* field_end = p;
  while (field_end < end && *field_end != ',' && *field_end != '\n' && *field_end != '\r' && *field_end != '"') ++field_end;
  if (field_end == end || *field_end == '"') return {};
  return {p, static_cast<size_t>(field_end - p)};
}

void CsvReader::Refill() {
  const size_t keep = filled_ - pos_;
  if (keep == buffer_.size()) buffer_.resize(2 * buffer_.size());  // one record fills the whole buffer
  else if (pos_ > 0) std::memmove(buffer_.data(), buffer_.data() + pos_, keep);
  buffer_offset_ += pos_;
  pos_ = 0;
  filled_ = keep;
  while (filled_ < buffer_.size()) {
    const ssize_t n = ::read(fd_, buffer_.data() + filled_, buffer_.size() - filled_);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(path_ + ": cannot read the CSV file (" + std::strerror(errno) + ")");
    if (n == 0) {
      at_eof_ = true;
      return;
    }
    filled_ += static_cast<size_t>(n);
  }
}

bool CsvReader::SplitRecord() {
  while (true) {
    fields_.clear();
    if (pos_ == filled_) {
      if (at_eof_) return false;
      Refill();
      continue;
    }
    const char* next = nullptr;
    const Split split = SplitUnquoted(buffer_.data() + pos_, buffer_.data() + filled_, at_eof_, fields_, &next);
    if (split == Split::kDone) {
      pos_ = static_cast<size_t>(next - buffer_.data());
      return true;
    }
    if (split == Split::kQuoted) {
      fields_.clear();
      if (SplitQuotedRecord()) return true;
    }
    Refill();  // the record goes on past the buffer: read more, split it again
  }
}

bool CsvReader::SplitQuotedRecord() {
  const char* data = buffer_.data();
  const size_t size = filled_;
  size_t at = pos_, used_scratch = 0;
  // Whether the record may go on past `size`: then the caller refills and this starts again.
  auto more = [&] { return at >= size && !at_eof_; };
  while (true) {
    if (more()) return false;
    if (at < size && data[at] == '"') {
      if (used_scratch == scratch_.size()) scratch_.emplace_back();
      std::string& out = scratch_[used_scratch++];
      out.clear();
      ++at;
      while (true) {
        if (more()) return false;
        if (at >= size) throw InputError(path_ + ": row " + std::to_string(row_) + ": unterminated quoted field");
        const char c = data[at];
        if (c == '"') {
          if (at + 1 < size && data[at + 1] == '"') {
            out += '"';
            at += 2;
            continue;
          }
          ++at;
          break;
        }
        out += c;
        ++at;
      }
      fields_.emplace_back(out);
      if (more()) return false;
      if (at < size && data[at] != ',' && data[at] != '\n' && data[at] != '\r')
        throw InputError(path_ + ": row " + std::to_string(row_) + ": text after a closing quote");
    } else {
      const size_t start = at;
      while (at < size && data[at] != ',' && data[at] != '\n' && data[at] != '\r') ++at;
      if (more()) return false;
      fields_.emplace_back(data + start, at - start);
    }
    if (at >= size) break;  // the end of the file ends the record
    if (data[at] == ',') {
      ++at;
      continue;
    }
    if (data[at] == '\r') {
      if (at + 1 == size && !at_eof_) return false;  // CRLF or a lone CR: the next byte decides
      ++at;
    }
    if (at < size && data[at] == '\n') ++at;
    break;
  }
  pos_ = at;
  return true;
}

}  // namespace percal::analysis
