// Thin RAII wrappers over SQLite: every call goes through one checking helper
// (SqliteCheck) that throws SqliteError with the database's message, and statements are
// reset when a StatementScope leaves scope, so a thrown error never leaves one half-run.
// Used by the study server (its store), by analysis (reading a study database) and by the
// simulated study database, so every SQLite result in percal is checked the same way.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace percal::storage {

struct SqliteError : std::runtime_error {
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code(code) {}
  int code;
};

// Throws SqliteError unless `rc` is one of the accepted codes (SQLITE_OK by default).
void SqliteCheck(sqlite3* db, int rc, const char* what, int accepted_a = SQLITE_OK, int accepted_b = SQLITE_OK);

class Database {
 public:
  enum class Mode { kReadWriteCreate, kReadOnly };
  // Opens `path`, creating it if needed unless kReadOnly; ":memory:" gives a private
  // in-memory database.
  explicit Database(const std::string& path, Mode mode = Mode::kReadWriteCreate);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void Exec(const std::string& sql);
  sqlite3* handle() const { return db_; }
  int64_t LastInsertRowId() const { return sqlite3_last_insert_rowid(db_); }
  int Changes() const { return sqlite3_changes(db_); }

 private:
  sqlite3* db_ = nullptr;
};

// A prepared statement, finalized on destruction. Bind parameters are 1-based,
// columns 0-based (as in SQLite).
class Statement {
 public:
  Statement(const Database& db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int i, int64_t v);
  Statement& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Statement& Bind(int i, double v);
  Statement& Bind(int i, const std::string& v);
  Statement& Bind(int i, const char* v) { return Bind(i, std::string(v)); }
  Statement& BindNull(int i);
  // Text bound without a copy: `v` must stay valid until the statement is reset (Run() resets
  // it), e.g. a caller's string for one Run().
  Statement& BindUnowned(int i, std::string_view v);
  Statement& Bind(int i, const std::optional<std::string>& v) { return v ? Bind(i, *v) : BindNull(i); }

  // True while a row is available; false when done.
  bool Step();
  // Runs a statement that returns no rows, then resets it.
  void Run();
  void Reset();

  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Double(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const;
  // The column's text without a copy; valid until the next Step() or Reset().
  std::string_view TextView(int col) const;
  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  int ColumnCount() const { return sqlite3_column_count(stmt_); }
  std::string ColumnName(int col) const { return sqlite3_column_name(stmt_, col); }
  int ColumnType(int col) const { return sqlite3_column_type(stmt_, col); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Resets a statement (and clears its bindings) when the scope ends.
class StatementScope {
 public:
  explicit StatementScope(Statement& s) : s_(s) {}
  ~StatementScope() { s_.Reset(); }
  StatementScope(const StatementScope&) = delete;
  StatementScope& operator=(const StatementScope&) = delete;

 private:
  Statement& s_;
};

// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless Commit() ran.
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  void Commit();

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace percal::storage
