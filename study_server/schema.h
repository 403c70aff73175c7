// The study database schema and its migrations. `meta.schema_version` holds the version;
// Migrate() applies the missing steps in one transaction and refuses databases written by a
// newer percal. The view `answers_export` is the contract with analysis (docs/formats.md).
#pragma once

#include <cstdint>
#include <string>

#include "storage/study_schema_version.h"
#include "study_server/sqlite_database.h"

namespace percal::study_server {

constexpr int kSchemaVersion = storage::kStudySchemaVersion;

// WAL, synchronous=FULL, foreign keys: every commit is on disk before COMMIT returns.
void ConfigureDurability(Database& db);
// Brings the schema to kSchemaVersion (or to `target` for tests of old versions).
void Migrate(Database& db, int target = kSchemaVersion);
int SchemaVersion(Database& db);

// A HIT's expiry as an SQL expression over the hits row aliased `h`: its reservation
// (hits.expires_at_ms) or `hit_timeout_ms` after its last answer, whichever is later. Since
// schema 7 an answer does not rewrite the HIT's row: the answers, which are durable, decide
// (the in-memory state keeps the same rule and a restart rebuilds it from the rows; this SQL,
// a scan since schema 9, is the reference for tests).
std::string HitExpirySql(int64_t hit_timeout_ms);

}  // namespace percal::study_server
