// The CLI's --config / --resolution rule (apps/idmp/cli_config.hpp).
#include <gtest/gtest.h>
#include <idmp/io/config_json.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "cli_config.hpp"
#include "support/errors.hpp"

namespace {
using idmp::test::error_of;
}  // namespace

TEST(CliConfig, ResolutionMovesDerivedKeysAndKeepsExplicitOnes) {
  const double M = 0.05;
  const idmp::MapperConfig expected = idmp::MapperConfig{}.at_resolution(M);
  // No file: exactly at_resolution of the defaults.
  const auto a = idmp::cli::resolve_config(std::nullopt, M);
  EXPECT_EQ(idmp::config_to_json(a), idmp::config_to_json(expected));
  EXPECT_DOUBLE_EQ(a.field.length_scale_m, idmp::FieldConfig{}.length_scale_m * M / idmp::FieldConfig::kDefaultResolution_m);

  // A file that pins leaf_size_m and names another resolution: the leaf size is kept, the flag wins
  // for the resolution, everything the file omits is derived from M.
  const auto path = std::filesystem::temp_directory_path() / ("idmp_cfg_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"({"field": {"leaf_size_m": 0.15, "resolution_m": 0.01}, "eta_dyn_m": 0.2})";
  const auto b = idmp::cli::resolve_config(path.string(), M);
  EXPECT_EQ(b.field.resolution_m, M);
  EXPECT_EQ(b.field.leaf_size_m, 0.15);
  EXPECT_EQ(b.eta_dyn_m, 0.2);
  EXPECT_EQ(b.field.length_scale_m, expected.field.length_scale_m);
  EXPECT_EQ(b.field.margin_m, expected.field.margin_m);
  EXPECT_EQ(b.eta_fuse_m, expected.eta_fuse_m);
  // Without --resolution the file applies to the plain defaults.
  const auto c = idmp::cli::resolve_config(path.string(), std::nullopt);
  EXPECT_EQ(c.field.resolution_m, 0.01);
  EXPECT_EQ(c.field.length_scale_m, idmp::FieldConfig{}.length_scale_m);
  std::filesystem::remove(path);
  EXPECT_NE(error_of([] { idmp::cli::resolve_config(std::nullopt, -1.0); }).find("--resolution"), std::string::npos);
}

TEST(CliConfig, ResolutionFlagOutsideBoundsNamesTheFlag) {
  for (double res : {1e9, 1e-9, 2.0}) {
    const std::string e = error_of([&] { idmp::cli::resolve_config(std::nullopt, res); });
    EXPECT_EQ(e.rfind("--resolution: ", 0), 0u) << e;
    EXPECT_NE(e.find("outside the supported resolutions [0.001, 1] m"), std::string::npos) << e;
  }
}
