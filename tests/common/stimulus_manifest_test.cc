// common/stimulus_manifest: the one policy on what is a bad manifest, each error naming the
// file and the line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/stimulus_manifest.h"

namespace percal::common {
namespace {

namespace fs = std::filesystem;

class StimulusManifestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("percal_manifest_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& content) {
    const fs::path p = ManifestPathOfSet(dir_);
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  // The message of the std::invalid_argument that reading `content` throws ("" if none).
  std::string ErrorOf(const std::string& content) {
    try {
      ReadStimulusManifest(Write(content));
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(StimulusManifestTest, ReadsRecordsInOrderSkippingBlankLines) {
  const auto entries = ReadStimulusManifest(Write("{\"id\":\"b\",\"kind\":\"trial\"}\n\n  \r\n{\"id\":\"a\"}\r\n"));
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].id, "b");
  EXPECT_EQ(entries[0].record.at("kind"), "trial");
  EXPECT_EQ(entries[0].text, "{\"id\":\"b\",\"kind\":\"trial\"}");
  EXPECT_EQ(entries[1].id, "a");
  EXPECT_EQ(entries[1].text, "{\"id\":\"a\"}");  // CR dropped
  EXPECT_EQ(entries[1].where, ManifestPathOfSet(dir_).string() + ":4");
}

TEST_F(StimulusManifestTest, BadLineNamesFileAndLine) {
  const std::string file = ManifestPathOfSet(dir_).string();
  std::string e = ErrorOf("{\"id\":\"a\"}\n{\"id\": \"b\",\n");
  EXPECT_EQ(e.rfind(file + ":2: not valid JSON", 0), 0u) << e;
  e = ErrorOf("{\"id\":\"a\"}\n[1, 2]\n");
  EXPECT_EQ(e, file + ":2: not a JSON object");
}

TEST_F(StimulusManifestTest, MissingOrEmptyIdIsAnError) {
  const std::string file = ManifestPathOfSet(dir_).string();
  EXPECT_EQ(ErrorOf("{\"kind\":\"trial\"}\n"), file + ":1: needs a non-empty string field \"id\"");
  EXPECT_EQ(ErrorOf("{\"id\":7}\n"), file + ":1: needs a non-empty string field \"id\"");
  EXPECT_EQ(ErrorOf("\n{\"id\":\"\"}\n"), file + ":2: needs a non-empty string field \"id\"");
}

TEST_F(StimulusManifestTest, DuplicateIdNamesBothLines) {
  const std::string file = ManifestPathOfSet(dir_).string();
  EXPECT_EQ(ErrorOf("{\"id\":\"a\"}\n{\"id\":\"b\"}\n{\"id\":\"a\"}\n"), file + ":3: duplicate id 'a' (first on line 1)");
}

TEST_F(StimulusManifestTest, MissingFileAndMissingFieldAreErrors) {
  try {
    ReadStimulusManifest(dir_ / "absent.jsonl");
    FAIL() << "no error for a missing manifest";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("absent.jsonl: cannot open the stimulus manifest"), std::string::npos) << e.what();
  }
  const auto entries = ReadStimulusManifest(Write("{\"id\":\"a\",\"gt_camera\":{\"width\":4}}\n"));
  EXPECT_EQ(entries[0].Field("gt_camera").at("width"), 4);
  try {
    entries[0].Field("images");
    FAIL() << "no error for a missing field";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), ManifestPathOfSet(dir_).string() + ":1: needs field \"images\"");
  }
}

}  // namespace
}  // namespace percal::common
