#include "storage/sqlite_database.h"

namespace percal::storage {

void SqliteCheck(sqlite3* db, int rc, const char* what, int accepted_a, int accepted_b) {
  if (rc == SQLITE_OK || rc == accepted_a || rc == accepted_b) return;
  std::string msg = std::string("SQLite: ") + what + ": " + sqlite3_errstr(rc);
  if (db) msg += std::string(" (") + sqlite3_errmsg(db) + ")";
  throw SqliteError(msg, rc);
}

Database::Database(const std::string& path, Mode mode) {
  const int flags = mode == Mode::kReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = "SQLite: cannot open '" + path + "': " + (db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError(msg, rc);
  }
  SqliteCheck(db_, sqlite3_busy_timeout(db_, 5000), "busy_timeout");
  SqliteCheck(db_, sqlite3_extended_result_codes(db_, 0), "extended_result_codes");
}

Database::~Database() { sqlite3_close_v2(db_); }

void Database::Exec(const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = "SQLite: " + sql.substr(0, 80) + ": " + (err ? err : sqlite3_errstr(rc));
    sqlite3_free(err);
    throw SqliteError(msg, rc);
  }
}

Statement::Statement(const Database& db, const std::string& sql) : db_(db.handle()) {
  SqliteCheck(db_, sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt_, nullptr), sql.substr(0, 80).c_str());
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::Bind(int i, int64_t v) {
  SqliteCheck(db_, sqlite3_bind_int64(stmt_, i, v), "bind int");
  return *this;
}
Statement& Statement::Bind(int i, double v) {
  SqliteCheck(db_, sqlite3_bind_double(stmt_, i, v), "bind double");
  return *this;
}
Statement& Statement::Bind(int i, const std::string& v) {
  SqliteCheck(db_, sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT), "bind text");
  return *this;
}
Statement& Statement::BindUnowned(int i, std::string_view v) {
  SqliteCheck(db_, sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_STATIC), "bind text");
  return *this;
}
Statement& Statement::BindNull(int i) {
  SqliteCheck(db_, sqlite3_bind_null(stmt_, i), "bind null");
  return *this;
}

bool Statement::Step() {
  const int rc = sqlite3_step(stmt_);
  SqliteCheck(db_, rc, sqlite3_sql(stmt_), SQLITE_ROW, SQLITE_DONE);
  return rc == SQLITE_ROW;
}

void Statement::Run() {
  StatementScope scope(*this);
  Step();
}

void Statement::Reset() {
  sqlite3_reset(stmt_);  // its return code repeats the last step's error, already reported
  sqlite3_clear_bindings(stmt_);
}

std::string Statement::Text(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, col)) : std::string();
}

std::string_view Statement::TextView(int col) const {
  const auto* p = sqlite3_column_text(stmt_, col);
  return p ? std::string_view(reinterpret_cast<const char*>(p), sqlite3_column_bytes(stmt_, col)) : std::string_view();
}

Transaction::Transaction(Database& db) : db_(db) { db_.Exec("BEGIN IMMEDIATE"); }

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::Commit() {
  db_.Exec("COMMIT");
  done_ = true;
}

}  // namespace percal::storage
