// Reading the study's answers: the SQLite view `answers_export` or its CSV export (same
// columns, docs/formats.md). Bad input (a missing or corrupt file, another schema version,
// missing columns, unparsable values) throws InputError naming the file, row and column.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/response_table.h"

namespace percal::analysis {

// Input a user must fix; the CLI maps it to exit code 2.
struct InputError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// The `meta.schema_version`s this reader understands: their `answers_export` views are the
// same columns (versions 3 and 4 changed only the server's own tables and indexes; version 5
// appends server_response_ms, which the reader does not need).
inline const std::vector<std::string> kSupportedSchemaVersions = {"2", "3", "4", "5", "6"};

// The export columns the analysis reads; the others of the contract are ignored.
const std::vector<std::string>& RequiredAnswerColumns();

ResponseTable LoadResponsesFromDatabase(const std::string& sqlite_path);
ResponseTable LoadResponsesFromCsv(const std::string& csv_path);

// Adds the image width of each stimulus from SET/manifest.jsonl (for horizontal-position
// groups); returns how many answered stimuli the manifest does not list.
int AttachStimulusManifest(ResponseTable& table, const std::string& stimulus_set_dir);

}  // namespace percal::analysis
