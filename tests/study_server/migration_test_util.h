// Helpers of the schema migration tests (schema8_migration_test.cc, schema9_migration_test.cc):
// a study large enough that a table rebuild spills out of a small page cache, and a migration
// killed in a child process just before its COMMIT.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "study_server/schema.h"

namespace percal::study_server::testing {

// 200 more completed HITs of 20 answers each (4,000 answers on stimulus s1, participant 1).
inline void AddBulkAnswers(const std::string& path) {
  Database db(path);
  db.Exec("WITH RECURSIVE n(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM n WHERE i < 199) "
          "INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms) SELECT 'bulk' || i, 1, 'completed', 20, 'then', 0 FROM n;"
          "WITH RECURSIVE n(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM n WHERE i < 3999) "
          "INSERT INTO answers(client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms, answered_at, answered_at_ms)"
          " SELECT 'bulk-answer-' || i, 'bulk' || (i / 20), i % 20, 1, 's1', 'left', 1, 1000, 'then', i FROM n;");
}

// Every answer's id, client id, HIT and position, in id order: what a migration must keep.
inline std::string AnswerRows(Database& db) {
  Statement q(db, "SELECT group_concat(id || ':' || client_answer_id || ':' || hit_id || ':' || position, ',') FROM (SELECT * FROM answers ORDER BY id)");
  return q.Step() ? q.Text(0) : std::string();
}

// Migrates `path` in a child that SIGKILLs itself at COMMIT. With an 8-page cache the rebuild
// has written (uncommitted) pages into the WAL by then; fails when the child did not die so or
// the log holds less than 100 KiB. Call it with ASSERT_NO_FATAL_FAILURE.
inline void MigrateKilledAtCommit(const std::string& path) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Database db(path);
    db.Exec("PRAGMA cache_size=8; PRAGMA foreign_keys=ON");
    sqlite3_commit_hook(db.handle(), [](void*) -> int { raise(SIGKILL); return 0; }, nullptr);
    Migrate(db);
    _exit(3);  // not reached
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "status " << status;
  ASSERT_TRUE(std::filesystem::exists(path + "-wal"));
  EXPECT_GT(std::filesystem::file_size(path + "-wal"), 100u * 1024) << "killed midway: the rebuild had written pages";
}

}  // namespace percal::study_server::testing
