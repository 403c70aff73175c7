// A fresh folder under the system temp dir, removed with its contents at scope exit, or kept
// (and its path printed) when the test that made it failed, so its files can be looked at.
//   testing::TempDir dir;                      // percal_stimuli_test_<pid>_<n>
//   const auto dir = testing::TempDir("name"); // percal_stimuli_test_<pid>_<n>_name
// It converts to the folder's path; `dir / "file"` is the path of a file inside it, as a string.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace percal::stimuli::testing {

class TempDir {
 public:
  explicit TempDir(const std::string& name = "") {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("percal_stimuli_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + (name.empty() ? "" : "_" + name));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    if (::testing::Test::HasFailure()) {
      std::cerr << "kept the failed test's folder " << path_ << "\n";
      return;
    }
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  operator const std::filesystem::path&() const { return path_; }
  std::string string() const { return path_.string(); }
  // Names of the entries directly inside, sorted.
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace percal::stimuli::testing
