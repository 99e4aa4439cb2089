// Planner configs <-> JSON through their for_each_field visitors, with the typed JSON assignment the
// mapper's config_json.cpp uses (libidmp/src/io/json_visit.hpp).
#include "idmp/plan/plan_config.hpp"

#include <fstream>
#include <sstream>

#include "idmp/types.hpp"
#include "io/json_visit.hpp"

namespace idmp::plan {
namespace {
using json = nlohmann::ordered_json;
using io_detail::apply_json_object;
using io_detail::json_key_error;

json to_object(const auto& s) {
  json j = json::object();
  io_detail::put_json_fields(j, s);
  return j;
}
}  // namespace

void apply_plan_config_json(PlanRequest& req, const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InvalidInput(source + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw InvalidInput(source + ": expected a JSON object");
  PlanRequest r = req;  // all or nothing
  for (const auto& item : j.items()) {
    const std::string key = item.key();
    if (key == "chomp") {
      apply_json_object(r.chomp, item.value(), source, "chomp.");
    } else if (key == "reactive") {
      apply_json_object(r.reactive, item.value(), source, "reactive.");
    } else if (key == "ompl") {
      apply_json_object(r.ompl, item.value(), source, "ompl.");
    } else if (key == "interactive") {
      apply_json_object(r.interactive, item.value(), source, "interactive.");
    } else {
      json one = json::object();
      one[key] = item.value();
      try {
        apply_json_object(r, one, source, "");
      } catch (const InvalidInput&) {
        bool known_top = false;
        std::string known = "chomp, reactive, ompl, interactive";
        PlanRequest probe;
        probe.for_each_field([&](const char* name, auto&) {
          known_top = known_top || key == name;
          known += std::string(", ") + name;
        });
        if (!known_top) json_key_error(source, key, "unknown key (known: " + known + ")");
        throw;
      }
    }
  }
  try {
    r.chomp.validate();
    r.reactive.validate();
    r.ompl.validate();
    r.interactive.validate();
    if (r.reactive_max_steps < 0) throw InvalidInput("reactive_max_steps is out of range");
    if (!(r.reactive_subgoal_tolerance_rad > 0)) throw InvalidInput("reactive_subgoal_tolerance_rad is out of range");
    if (r.reactive_stall_steps < 0) throw InvalidInput("reactive_stall_steps is out of range");
    if (r.reactive_max_replans < 0) throw InvalidInput("reactive_max_replans is out of range");
  } catch (const InvalidInput& e) {
    throw InvalidInput(source + ": " + e.what());
  }
  req = std::move(r);
}

void load_plan_config_file(PlanRequest& req, const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InvalidInput("cannot read planner config " + path);
  std::ostringstream ss;
  ss << f.rdbuf();
  apply_plan_config_json(req, ss.str(), path);
}

std::string plan_config_to_json(const PlanRequest& req, int indent) {
  json j = json::object();
  j["chomp"] = to_object(req.chomp);
  j["reactive"] = to_object(req.reactive);
  j["ompl"] = to_object(req.ompl);
  j["interactive"] = to_object(req.interactive);
  io_detail::put_json_fields(j, req);
  return j.dump(indent);
}

}  // namespace idmp::plan
