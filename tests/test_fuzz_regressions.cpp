// Replays every file in tests/fuzz_regressions/<target>/ through the same parser entry points the libFuzzer
// targets use (tests/fuzz/fuzz_entry.hpp): each input must parse or throw idmp::InvalidInput, never crash
// or throw anything else. New reproducers: drop the file into the folder (run_fuzzers.sh IDMP_FUZZ_COLLECT=1).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <vector>

#include "fuzz/fuzz_entry.hpp"

namespace fs = std::filesystem;

namespace {

using Entry = void (*)(const std::uint8_t*, std::size_t);
const std::map<std::string, Entry>& entries() {
  static const std::map<std::string, Entry> e = {{"png", idmp_fuzz::png_entry},
                                                 {"pose", idmp_fuzz::pose_entry},
                                                 {"intrinsics", idmp_fuzz::intrinsics_entry},
                                                 {"ply", idmp_fuzz::ply_entry},
                                                 {"config", idmp_fuzz::config_entry},
                                                 {"map", idmp_fuzz::map_entry},
                                                 {"scenario", idmp_fuzz::scenario_entry}};
  return e;
}

// Known open bugs in parsers owned by others: skipped (with the reason) until fixed, then delete the line.
const std::map<std::string, std::string>& known_issues() {
  static const std::map<std::string, std::string> k = {
      // Fixed: the three crashes the fuzzers and edge cases found (JSON number overflow in the config
      // and intrinsics parsers, PLY vertex count beyond the file) are now one-line InvalidInput errors.
  };
  return k;
}

struct Case {
  std::string target;
  fs::path file;
};
// Readable test parameters in gtest/ctest output instead of a byte dump.
void PrintTo(const Case& c, std::ostream* os) { *os << c.target << "/" << c.file.filename().string(); }

std::vector<Case> cases() {
  std::vector<Case> out;
  // Not __FILE__: ccache's CCACHE_BASEDIR makes it relative to the build directory.
  const fs::path root = fs::path(IDMP_TEST_SOURCE_DIR) / "fuzz_regressions";
  for (const auto& [target, entry] : entries()) {
    if (!fs::is_directory(root / target)) continue;
    for (const auto& f : fs::directory_iterator(root / target))
      if (f.is_regular_file()) out.push_back({target, f.path()});
  }
  return out;
}

class FuzzRegression : public testing::TestWithParam<Case> {};

TEST_P(FuzzRegression, ParsesOrRejectsCleanly) {
  const Case& c = GetParam();
  const std::string key = c.target + "/" + c.file.filename().string();
  if (auto it = known_issues().find(key); it != known_issues().end()) GTEST_SKIP() << "known bug: " << it->second;
  std::ifstream in(c.file, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    entries().at(c.target)(bytes.data(), bytes.size());
  } catch (const idmp::InvalidInput&) {
    // The documented rejection.
  } catch (const std::exception& e) {
    FAIL() << key << ": escaped as a non-InvalidInput exception: " << e.what();
  }
}

TEST(FuzzRegression, EveryTargetHasInputs) {
  for (const auto& [target, entry] : entries()) {
    bool any = false;
    for (const Case& c : cases()) any = any || c.target == target;
    EXPECT_TRUE(any) << "no inputs for " << target;
  }
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string n = info.param.target + "_" + info.param.file.stem().string();
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Inputs, FuzzRegression, testing::ValuesIn(cases()), case_name);

}  // namespace
