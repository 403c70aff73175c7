// The WAL write coalescing VFS: commits of every size, read back by another connection while the
// frames are still in the WAL, and after a checkpoint by a fresh one.
#include <gtest/gtest.h>

#include <string>

#include "study_server/schema.h"
#include "study_server/sqlite_database.h"
#include "study_server/wal_write_coalescing_vfs.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace {

std::string Blob(int row, int bytes) {
  std::string b(static_cast<size_t>(bytes), '\0');
  for (int k = 0; k < bytes; ++k) b[static_cast<size_t>(k)] = static_cast<char>((row * 31 + k * 7) & 0xff);
  return b;
}

// Rows whose blob matches Blob(id, size), and all rows.
std::pair<int64_t, int64_t> Check(Database& db) {
  Statement q(db, "SELECT id, b FROM t");
  int64_t good = 0, all = 0;
  while (q.Step()) {
    const std::string b = q.Text(1);
    good += b == Blob(static_cast<int>(q.Int(0)), static_cast<int>(b.size())), ++all;
  }
  return {good, all};
}

TEST(WalWriteCoalescing, CommitsOfEverySizeReadBackWhileInTheWalAndAfterReopening) {
  InstallWalWriteCoalescing();
  ASSERT_STREQ(sqlite3_vfs_find(nullptr)->zName, "percal-wal-coalescing") << "the default VFS";
  const auto dir = FreshTempDir("wal_coalescing");
  const auto path = (dir / "t.sqlite").string();
  int64_t rows = 0;
  {
    Database db(path);
    ConfigureDurability(db);
    db.Exec("PRAGMA wal_autocheckpoint=0; CREATE TABLE t(id INTEGER PRIMARY KEY, b BLOB NOT NULL)");
    Statement insert(db, "INSERT INTO t(id, b) VALUES(?, ?)");
    // Transactions of 1..60 rows of 3,000-9,000 bytes: gathered writes of many lengths, from a
    // few KiB to about 0.5 MiB, across the 64 KiB pieces and the unix VFS's 128 KiB limit.
    for (int n = 1; n <= 60; ++n) {
      Transaction txn(db);
      for (int i = 0; i < n; ++i, ++rows) {
        const int size = 3000 + static_cast<int>((rows * 977) % 6000);
        insert.Bind(1, rows).Bind(2, Blob(static_cast<int>(rows), size)).Run();
      }
      txn.Commit();
    }
    Database reader(path);  // reads the frames from the WAL file
    EXPECT_EQ(Check(reader), std::make_pair(rows, rows));
    Statement frames(db, "PRAGMA wal_checkpoint(PASSIVE)");
    ASSERT_TRUE(frames.Step());
    EXPECT_GT(frames.Int(1), 500) << "the WAL held the commits";
  }
  Database fresh(path);
  EXPECT_EQ(Check(fresh), std::make_pair(rows, rows));
  Statement ok(fresh, "PRAGMA integrity_check");
  ASSERT_TRUE(ok.Step());
  EXPECT_EQ(ok.Text(0), "ok");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
