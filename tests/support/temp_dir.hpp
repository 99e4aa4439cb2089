#pragma once
// A fresh scratch directory per test, removed again afterwards (the io tests write real files).
#include <unistd.h>

#include <filesystem>
#include <string>

namespace idmp::test {

/// temp/idmp_test_<tag>_<pid>, emptied on construction (created unless create = false, for tests
/// whose writer must create it) and removed on destruction. Hold one as a fixture member.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag, bool create = true)
      : path(std::filesystem::temp_directory_path() / ("idmp_test_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    if (create) std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  /// The path of `name` inside the directory, as a string for the io APIs.
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

}  // namespace idmp::test
