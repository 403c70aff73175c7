// A simulated study (analysis/simulated_observers.h) written as the study server writes its
// answers: the export's CSV, or a database with the export's view, for tests, demos and
// `percal simulate`. Kept out of percal_analysis, which only reads studies.
#pragma once

#include <string>

#include "analysis/response_table.h"

namespace percal::simulation {

// Writes the table in the export's CSV format (every column of docs/formats.md), atomically.
void WriteAnswersCsv(const analysis::ResponseTable& table, const std::string& path);
// Writes a database with meta(schema_version) and a table `answers_export` in the export's
// columns (stands in for the server's view in tests), atomically.
void WriteAnswersDatabase(const analysis::ResponseTable& table, const std::string& path, const std::string& schema_version = "3");

}  // namespace percal::simulation
