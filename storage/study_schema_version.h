// The study database's schema versions, stated once for the server that writes the database
// and the analysis that reads it (meta.schema_version, docs/formats.md). Bump
// kStudySchemaVersion with each migration (study_server/schema.cc); raise
// kOldestReadableSchemaVersion only when the `answers_export` view drops or changes a column
// the analysis reads.
#pragma once

namespace percal::storage {

constexpr int kStudySchemaVersion = 9;
// Versions 2 to 9 share the answers_export columns the analysis reads (3, 4, 6, 7, 8 and 9
// changed only the server's own tables and indexes; 5 appends server_response_ms).
constexpr int kOldestReadableSchemaVersion = 2;

}  // namespace percal::storage
