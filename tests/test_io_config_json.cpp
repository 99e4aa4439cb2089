// Config JSON: round trip through every visited key, unknown keys and wrong types.
#include "support/errors.hpp"
#include <gtest/gtest.h>
#include <idmp/io/config_json.hpp>
#include <nlohmann/json.hpp>

#include <functional>

namespace {

using idmp::test::error_of;

}  // namespace

TEST(IoConfigJson, DefaultsListEveryVisitedKey) {
  const auto j = nlohmann::json::parse(idmp::config_to_json(idmp::MapperConfig{}));
  idmp::MapperConfig c;
  std::size_t n_mapper = 0, n_field = 0;
  c.for_each_field([&](const char* name, auto&) {
    ++n_mapper;
    EXPECT_TRUE(j.contains(name)) << name;
  });
  c.field.for_each_field([&](const char* name, auto&) {
    ++n_field;
    EXPECT_TRUE(j["field"].contains(name)) << name;
  });
  EXPECT_EQ(j.size(), n_mapper + 1);
  EXPECT_EQ(j["field"].size(), n_field);
  EXPECT_EQ(j["field"]["kernel"], "se");
  EXPECT_EQ(j["cull"], "octree");
  EXPECT_DOUBLE_EQ(j["field"]["resolution_m"].get<double>(), idmp::FieldConfig::kDefaultResolution_m);
}

TEST(IoConfigJson, RoundTripKeepsEveryValue) {
  idmp::MapperConfig c;
  c.field.kernel = idmp::KernelType::Matern32;
  c.field.length_scale_m = 0.0314159;
  c.eta_dyn_m = 0.077;
  c.pixel_stride = 3;
  c.cull = idmp::CullMethod::Embree;
  const idmp::MapperConfig back = idmp::config_from_json(idmp::config_to_json(c), "mem");
  EXPECT_EQ(idmp::config_to_json(back), idmp::config_to_json(c));
  EXPECT_EQ(back.field.kernel, idmp::KernelType::Matern32);
  EXPECT_EQ(back.field.length_scale_m, 0.0314159);  // shortest round-trip printing: exact
  EXPECT_EQ(back.cull, idmp::CullMethod::Embree);
  EXPECT_EQ(back.pixel_stride, 3);
}

TEST(IoConfigJson, PartialFileKeepsOtherDefaults) {
  const auto c = idmp::config_from_json(R"({"field": {"noise_var": 0.05}, "pixel_stride": 2})", "cfg.json");
  EXPECT_EQ(c.field.noise_var, 0.05);
  EXPECT_EQ(c.pixel_stride, 2);
  EXPECT_EQ(c.field.leaf_size_m, idmp::FieldConfig{}.leaf_size_m);
  EXPECT_EQ(c.eta_fuse_m, idmp::MapperConfig{}.eta_fuse_m);
}

TEST(IoConfigJson, ErrorsNameTheKey) {
  EXPECT_EQ(error_of([] { idmp::config_from_json(R"({"field": {"lenght_scale_m": 1}})", "my.json"); })
                .rfind("my.json: key 'field.lenght_scale_m': unknown key", 0),
            0u);
  EXPECT_EQ(error_of([] { idmp::config_from_json(R"({"eta_fuse": 1})", "my.json"); }).rfind("my.json: key 'eta_fuse': unknown key", 0),
            0u);
  EXPECT_EQ(error_of([] { idmp::config_from_json(R"({"eta_dyn_m": "big"})", "my.json"); }),
            "my.json: key 'eta_dyn_m': expected a number, got \"big\"");
  EXPECT_EQ(error_of([] { idmp::config_from_json(R"({"pixel_stride": 1.5})", "my.json"); }),
            "my.json: key 'pixel_stride': expected an integer, got 1.5");
  EXPECT_NE(error_of([] { idmp::config_from_json(R"({"field": {"kernel": "gauss"}})", "my.json"); })
                .find("my.json: key 'field.kernel': "),
            std::string::npos);
  EXPECT_NE(error_of([] { idmp::config_from_json(R"({"cull": 3})", "my.json"); }).find("key 'cull': expected a string"),
            std::string::npos);
  EXPECT_EQ(error_of([] { idmp::config_from_json(R"({"field": 3})", "my.json"); }), "my.json: key 'field': expected an object, got 3");
  EXPECT_EQ(error_of([] { idmp::config_from_json("{\n\"a\": ,\n}", "my.json"); }), "my.json:2: invalid JSON");
  EXPECT_EQ(error_of([] { idmp::config_from_json("[1]", "my.json"); }), "my.json: expected a JSON object {...}");
  // Values are validated too.
  EXPECT_NE(error_of([] { idmp::config_from_json(R"({"field": {"noise_var": -1}})", "my.json"); }).find("my.json: config: noise_var"),
            std::string::npos);
  EXPECT_NE(error_of([] { idmp::config_from_file("/nonexistent/cfg.json"); }).find("/nonexistent/cfg.json"), std::string::npos);
}

// Issue 14, items 2 and 3: insane or cost-exploding lengths are refused with the key named, while the
// defaults stay valid across the whole supported resolution range.
TEST(IoConfigJson, LengthsOutsideSaneBoundsNameTheKey) {
  const std::pair<const char*, const char*> bad[] = {
      {R"({"field": {"resolution_m": 1e9}})", "resolution_m = 1e+09 is outside"},
      {R"({"field": {"resolution_m": 1e-9}})", "resolution_m = 1e-09 is outside"},
      {R"({"field": {"leaf_size_m": 5}})", "leaf_size_m = 5 is outside"},         // hung for > 60 s
      {R"({"field": {"margin_m": 1e6}})", "margin_m = 1e+06 is outside"},         // hung for > 60 s
      {R"({"field": {"length_scale_m": 2}})", "length_scale_m = 2 is outside"},
      {R"({"field": {"min_spacing_m": 1e-6}})", "min_spacing_m = 1e-06 is outside"},
      {R"({"field": {"truncation_tol": 1e-300}})", "truncation_tol must be in"},
      {R"({"field": {"length_scale_m": 0.1, "leaf_size_m": 0.05}})", "length_scale_m = 0.1 must be <= leaf_size_m"},
      {R"({"eta_dyn_m": 1e3})", "eta_dyn_m = 1000 m is more than 25 x field.resolution_m"},
      {R"({"insert_tangent_radius_m": 1})", "insert_tangent_radius_m"},
      {R"({"depth_noise_m_per_m2": 5})", "depth_noise_m_per_m2 must be in"},
  };
  for (const auto& [json, expected] : bad) {
    const std::string e = error_of([&] { idmp::config_from_json(json, "c.json"); });
    EXPECT_EQ(e.rfind("c.json: config: ", 0), 0u) << json << " -> " << e;
    EXPECT_NE(e.find(expected), std::string::npos) << json << " -> " << e;
  }
  for (double res : {1e-3, 0.005, 0.02, 0.1, 1.0})
    EXPECT_NO_THROW(idmp::MapperConfig{}.at_resolution(res).validate()) << res;
  // A file that only moves the resolution keeps the default lengths; within a sane range that is fine.
  for (const char* res : {"0.01", "0.05", "0.1"})
    EXPECT_NO_THROW(idmp::config_from_json(std::string(R"({"field": {"resolution_m": )") + res + "}}", "r.json")) << res;
}

