// Planner config JSON through the for_each_field visitors: every key round-trips, unknown keys and
// wrong types are one-line errors naming the key, and bad values are rejected by validate().
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "idmp/plan/plan_config.hpp"
#include "idmp/types.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
std::string error_of(PlanRequest& r, const std::string& text) {
  try {
    apply_plan_config_json(r, text, "PLAN.json");
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST(PlanConfig, EveryKeyIsSetAndRoundTrips) {
  // Change every numeric key of every section (x1.5 / +1 / toggled), write, read into defaults.
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(plan_config_to_json(PlanRequest{}));
  int keys = 0;
  for (auto& [section, obj] : j.items()) {
    auto bump = [&](nlohmann::ordered_json& v) {
      ++keys;
      if (v.is_boolean()) v = !v.get<bool>();
      else if (v.is_number_integer()) v = v.get<long long>() + 1;
      else v = v.get<double>() * 1.5 + 0.001;
    };
    if (obj.is_object()) {
      for (auto& [k, v] : obj.items()) bump(v);
    } else {
      bump(obj);
    }
  }
  EXPECT_GE(keys, 40);
  // Keep the reactive ordering constraints valid after scaling (influence > full > safety all x1.5).
  PlanRequest r;
  ASSERT_EQ(error_of(r, j.dump()), "");
  EXPECT_EQ(nlohmann::ordered_json::parse(plan_config_to_json(r)), j);
  EXPECT_EQ(r.chomp.num_waypoints, PlanRequest{}.chomp.num_waypoints + 1);
  EXPECT_EQ(r.ompl.simplify, !PlanRequest{}.ompl.simplify);
  EXPECT_DOUBLE_EQ(r.reactive.dt_s, PlanRequest{}.reactive.dt_s * 1.5 + 0.001);
}

TEST(PlanConfig, UnknownKeysAndBadValuesAreOneLineErrors) {
  PlanRequest r;
  const std::string e1 = error_of(r, R"({"chomp": {"learning_rat": 0.1}})");
  EXPECT_NE(e1.find("PLAN.json: key 'chomp.learning_rat': unknown key"), std::string::npos) << e1;
  EXPECT_EQ(e1.find('\n'), std::string::npos);
  const std::string e2 = error_of(r, R"({"rrt": {}})");
  EXPECT_NE(e2.find("key 'rrt': unknown key"), std::string::npos) << e2;
  const std::string e3 = error_of(r, R"({"ompl": {"seed": "one"}})");
  EXPECT_NE(e3.find("key 'ompl.seed': expected an integer"), std::string::npos) << e3;
  const std::string e4 = error_of(r, R"({"chomp": {"num_waypoints": 2}})");
  EXPECT_NE(e4.find("num_waypoints"), std::string::npos) << e4;
  EXPECT_NE(error_of(r, R"({"ompl": {"seed": -1}})").find("out of range"), std::string::npos);
  EXPECT_NE(error_of(r, "{not json").find("not valid JSON"), std::string::npos);
  // A failed file leaves the request untouched (all or nothing).
  EXPECT_NE(error_of(r, R"({"chomp": {"max_iterations": 7, "bogus": 1}})"), "");
  EXPECT_EQ(r.chomp.max_iterations, PlanRequest{}.chomp.max_iterations);
  EXPECT_EQ(error_of(r, R"({"chomp": {"max_iterations": 7}, "reactive_max_steps": 9})"), "");
  EXPECT_EQ(r.chomp.max_iterations, 7);
  EXPECT_EQ(r.reactive_max_steps, 9);
}
