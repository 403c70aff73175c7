// Builds a ResponseTable from rows of text fields, whatever their source (CSV, SQLite):
// one place that maps column names, checks them and parses values.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "analysis/id_index.h"
#include "analysis/response_table.h"

namespace percal::analysis {

class ResponseTableBuilder {
 public:
  // Throws InputError listing the required columns missing from `header`.
  ResponseTableBuilder(const std::vector<std::string>& header, std::string source);

  // `fields` in header order; `row` (1-based data row) is used in error messages.
  void AddRow(const std::vector<std::string_view>& fields, size_t row);

  // Room for about `answers` rows (a CSV reader's estimate from the file size): saves the
  // answer vector's regrowth and its page faults.
  void Reserve(size_t answers);

  // Starts the memory access of the stimulus index for `stimulus_id`, a row or so before its
  // AddRow (the index is larger than the caches; a miss cost about a third of the CSV load).
  void PrefetchStimulus(std::string_view stimulus_id) const { stimulus_index_.Prefetch(IdIndex::Hash(stimulus_id)); }
  int stimulus_column() const;  // position of stimulus_id in the header

  size_t column_count() const { return column_count_; }
  ResponseTable Finish();

 private:
  enum Column : int;
  [[noreturn]] void Fail(size_t row, const char* column, std::string_view value, const char* why) const;
  double Number(const std::vector<std::string_view>& f, int col, size_t row, bool allow_empty) const;
  int Flag(const std::vector<std::string_view>& f, int col, size_t row, bool allow_empty) const;
  int32_t Intern(IdIndex& ids, std::vector<std::string>& names, std::string_view key, bool& inserted);

  std::string source_;
  size_t column_count_ = 0;
  std::vector<int> col_;  // required column -> position in header
  IdIndex participant_index_, hit_index_, stimulus_index_;
  std::vector<std::string> stimulus_ids_;
  AnswerRecord last_;  // the previous row's participant and HIT
  ResponseTable table_;
};

}  // namespace percal::analysis
