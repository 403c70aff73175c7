// The study database schema and its migrations. `meta.schema_version` holds the version;
// Migrate() applies the missing steps in one transaction and refuses databases written by a
// newer percal. The view `answers_export` is the contract with analysis (docs/formats.md).
#pragma once

#include "study_server/sqlite_database.h"

namespace percal::study_server {

constexpr int kSchemaVersion = 6;

// WAL, synchronous=FULL, foreign keys: every commit is on disk before COMMIT returns.
void ConfigureDurability(Database& db);
// Brings the schema to kSchemaVersion (or to `target` for tests of old versions).
void Migrate(Database& db, int target = kSchemaVersion);
int SchemaVersion(Database& db);

}  // namespace percal::study_server
