// common/: atomic writes leave the old file or the new one and no temporary; whole-file reads
// keep every byte; ShellQuote
// survives /bin/sh; hex tokens; UTC formatting; the resource folder; the stimulus labels.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "common/file_contents.h"
#include "common/hex_token.h"
#include "common/resource_dir.h"
#include "common/shell_quote.h"
#include "common/stimulus_labels.h"
#include "common/utc_time.h"

namespace percal::common {
namespace {

namespace fs = std::filesystem;

class CommonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("percal_common_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Read(const fs::path& p) { return ReadFileContents(p); }
  size_t Entries() { return std::distance(fs::directory_iterator(dir_), fs::directory_iterator()); }
  fs::path dir_;
};

TEST_F(CommonTest, AtomicWriteReplacesOrKeepsTheOldFile) {
  const std::string path = (dir_ / "a.json").string();
  WriteFileAtomically(path, "old\n");
  EXPECT_EQ(Read(path), "old\n");
  EXPECT_THROW(WriteFileAtomically(path, [](std::ostream& out) {
                 out << "half";
                 throw std::runtime_error("writer failed");
               }),
               std::runtime_error);
  EXPECT_EQ(Read(path), "old\n");
  EXPECT_EQ(Entries(), 1u) << "the temporary is removed";
  WriteFileAtomically(path, "new\n");
  EXPECT_EQ(Read(path), "new\n");
  EXPECT_EQ(Entries(), 1u);
  // A missing folder is the caller's input: invalid_argument, nothing written.
  EXPECT_THROW(WriteFileAtomically((dir_ / "no/such/dir.json").string(), "x"), std::invalid_argument);
  // Renaming over a folder fails: runtime_error, the temporary is gone.
  fs::create_directories(dir_ / "taken" / "inside");
  EXPECT_THROW(WriteFileAtomically((dir_ / "taken").string(), "x"), std::runtime_error);
  EXPECT_EQ(Entries(), 2u);
}

TEST_F(CommonTest, ReadFileContentsKeepsEveryByteAndNamesAMissingFile) {
  const std::string bytes("line\r\nnul\0end\n\xff", 15);
  {
    std::ofstream out(dir_ / "bytes.bin", std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  EXPECT_EQ(ReadFileContents(dir_ / "bytes.bin"), bytes);
  WriteFileAtomically((dir_ / "empty").string(), "");
  EXPECT_EQ(ReadFileContents(dir_ / "empty"), "");
  try {
    ReadFileContents(dir_ / "missing.json");
    ADD_FAILURE() << "a missing file must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos) << e.what();
  }
}

TEST_F(CommonTest, TemporarySiblingKeepsFolderAndExtension) {
  const fs::path a = TemporarySiblingPath((dir_ / "img.png").string()), b = TemporarySiblingPath((dir_ / "img.png").string());
  EXPECT_EQ(a.parent_path(), dir_);
  EXPECT_EQ(a.extension(), ".png");
  EXPECT_NE(a, b);
}

TEST_F(CommonTest, ShellQuoteSurvivesTheShell) {
  for (const std::string word : {"plain", "it's", "a b", "$HOME `x` \"q\" \\ ;|&", "''", ""}) {
    const std::string out = (dir_ / "out.txt").string();
    const std::string cmd = "printf %s " + ShellQuote(word) + " > " + ShellQuote(out);
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_EQ(Read(out), word) << cmd;
  }
}

TEST(Common, HexTokens) {
  unsigned n = 0;
  EXPECT_EQ(HexToken(20, [&] { return n++; }), "0123456789abcdef0123");
  const std::string t = RandomHexToken(32);
  EXPECT_TRUE(IsHexToken(t, 32)) << t;
  EXPECT_NE(t, RandomHexToken(32));
  EXPECT_FALSE(IsHexToken(t, 31));
  EXPECT_FALSE(IsHexToken(std::string(32, 'g'), 32));
  EXPECT_FALSE(IsHexToken(std::string(32, 'A'), 32));
}

TEST(Common, StimulusLabelsRoundTripAndNameTheAllowedValues) {
  for (StimulusKind k : {StimulusKind::kTrial, StimulusKind::kSentinel}) EXPECT_EQ(ParseStimulusKind(ToString(k)), k);
  for (Experiment e : {Experiment::kExp1, Experiment::kExp2, Experiment::kExp2a}) EXPECT_EQ(ParseExperiment(ToString(e)), e);
  for (SentinelFault f : {SentinelFault::kNone, SentinelFault::kTilted, SentinelFault::kFloating})
    EXPECT_EQ(ParseSentinelFault(ToString(f)), f);
  EXPECT_EQ(ToString(StimulusKind::kSentinel), "sentinel");
  EXPECT_EQ(ToString(Experiment::kExp2a), "exp2a");
  EXPECT_EQ(ToString(SentinelFault::kNone), "");
  try {
    ParseStimulusKind("Trial");
    FAIL() << "case matters";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "kind must be trial or sentinel, not 'Trial'");
  }
  EXPECT_THROW(ParseExperiment("exp3"), std::invalid_argument);
  EXPECT_THROW(ParseSentinelFault("none"), std::invalid_argument);
}

TEST(Common, UtcFormats) {
  EXPECT_EQ(IsoUtcMillis(1781631520123), "2026-06-16T17:38:40.123Z");
  EXPECT_EQ(IsoUtcSeconds(1781631520), "2026-06-16T17:38:40Z");
  EXPECT_EQ(UtcDate(1781631520), "2026-06-16");
  EXPECT_EQ(UtcNowIso8601().size(), 20u);
}

TEST(Common, ResourceDirOfABuildTreeIsTheSourceTree) {
  // Test binaries run from the build tree, which holds no share/percal.
  EXPECT_EQ(fs::canonical(ResourceDir()), fs::canonical(PERCAL_SOURCE_DIR));
  EXPECT_TRUE(fs::is_regular_file(ResourcePath("renderer_scripts/render_jobs.py")));
  EXPECT_TRUE(fs::is_regular_file(ResourcePath("study_server/web/index.html")));
}

}  // namespace
}  // namespace percal::common
