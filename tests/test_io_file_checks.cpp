// Issue 14, items 5, 7 and 13: readers look at a file's type, size and magic before reading it, and
// saves are durable and clean up after saves that were killed.
#include "support/errors.hpp"
#include <gtest/gtest.h>
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>
#include <idmp/io/points_io.hpp>

#include <filesystem>
#include <fstream>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using idmp::test::error_of;

namespace {

struct IoFileChecks : ::testing::Test {
  idmp::test::TempDir tmp{"filechecks"};
  const fs::path dir = tmp.path;
  std::string p(const std::string& name) const { return tmp / name; }
};

long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

// A pid that certainly belonged to a process and no longer does: a child that has exited and been reaped.
pid_t dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

}  // namespace

TEST_F(IoFileChecks, MapLoaderNamesADirectoryOrDevice) {
  const std::string d = p("maps.idmpmap");
  fs::create_directories(d);
  EXPECT_EQ(error_of([&] { idmp::load_map(d); }), d + ": cannot read map file: is a directory");
  EXPECT_EQ(error_of([] { idmp::load_map("/dev/zero"); }), "/dev/zero: cannot read map file: is not a regular file");
}

TEST_F(IoFileChecks, MapLoaderChecksMagicBeforeReadingALargeFile) {
  // A sparse 1 GiB file that is not a map: reading it whole first (the old loader) costs 1 GiB of memory.
  const std::string big = p("big.bin");
  std::ofstream(big) << "not a map";
  fs::resize_file(big, std::uintmax_t{1} << 30);
  const long before_kb = peak_rss_kb();
  EXPECT_EQ(error_of([&] { idmp::load_map(big); }), big + ": not an idmp map file (bad magic)");
  EXPECT_LT(peak_rss_kb() - before_kb, 64 * 1024) << "the loader read the whole file";
}

TEST_F(IoFileChecks, OtherReadersNameADirectory) {
  const std::string d = p("dir.json");
  fs::create_directories(d);
  EXPECT_EQ(error_of([&] { idmp::config_from_file(d); }), d + ": cannot read config file: is a directory");
  EXPECT_NE(error_of([&] { idmp::read_query_csv(d); }).find(d + ": cannot read CSV file: is a directory"), std::string::npos);
  EXPECT_NE(error_of([&] { idmp::read_points_ply(d); }).find("is a directory"), std::string::npos);
  EXPECT_NE(error_of([] { idmp::config_from_file("/dev/zero"); }).find("is not a regular file"), std::string::npos);
  // A config file far larger than any config is refused before it is read.
  const std::string huge = p("huge.json");
  std::ofstream(huge) << "{}";
  fs::resize_file(huge, std::uintmax_t{64} << 20);
  EXPECT_NE(error_of([&] { idmp::config_from_file(huge); }).find("bytes (more than"), std::string::npos);
}

TEST_F(IoFileChecks, SaveRemovesTemporariesOfKilledSavesOnly) {
  const std::string map = p("m.idmpmap");
  const std::string stale = map + ".tmp." + std::to_string(dead_pid()) + ".17";
  const std::string live = map + ".tmp." + std::to_string(::getpid()) + ".18";  // a save in progress here
  const std::string other = p("other.idmpmap.tmp.1.1");                      // another target's
  const std::string not_ours = map + ".tmp.notes";
  for (const auto& f : {stale, live, other, not_ours}) std::ofstream(f) << "partial";
  idmp::save_map(map, idmp::MapperConfig{}, Eigen::Matrix3Xd::Zero(3, 4));
  EXPECT_FALSE(fs::exists(stale)) << "temporary of a dead process left behind";
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(not_ours));
  EXPECT_EQ(idmp::load_map(map).points_W.cols(), 4);
  // Exactly the map and the three kept files: the save left no temporary of its own.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 4);
}

TEST_F(IoFileChecks, FailedSaveKeepsTheOldMap) {
  const std::string map = p("keep.idmpmap");
  idmp::save_map(map, idmp::MapperConfig{}, Eigen::Matrix3Xd::Ones(3, 2));
  // The target is now a non-empty directory: the rename fails, the error names it, nothing is left.
  const std::string blocked = p("blocked.idmpmap");
  fs::create_directories(fs::path(blocked) / "child");
  EXPECT_NE(error_of([&] { idmp::save_map(blocked, idmp::MapperConfig{}, Eigen::Matrix3Xd::Zero(3, 1)); })
                .find(blocked),
            std::string::npos);
  EXPECT_EQ(idmp::load_map(map).points_W.cols(), 2);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}
