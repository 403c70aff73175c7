// The study server's names for the SQLite wrapper, which lives in storage/ (shared with
// analysis and the simulated study database). Kept so study_server code says Database,
// Statement, ... without a namespace.
#pragma once

#include "storage/sqlite_database.h"

namespace percal::study_server {

using storage::Database;
using storage::SqliteCheck;
using storage::SqliteError;
using storage::Statement;
using storage::StatementScope;
using storage::Transaction;

}  // namespace percal::study_server
