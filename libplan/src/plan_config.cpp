// Planner configs <-> JSON through their for_each_field visitors (the same pattern as the mapper's
// config_json.cpp in libidmp).
#include "idmp/plan/plan_config.hpp"

#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "idmp/types.hpp"

namespace idmp::plan {
namespace {
using json = nlohmann::ordered_json;

[[noreturn]] void key_error(const std::string& source, const std::string& key, const std::string& what) {
  throw InvalidInput(source + ": key '" + key + "': " + what);
}

template <class T>
void assign(T& member, const json& v, const std::string& source, const std::string& key) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) key_error(source, key, "expected true or false, got " + v.dump());
    member = v.get<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (!v.is_number()) key_error(source, key, "expected a number, got " + v.dump());
    member = v.get<double>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) key_error(source, key, "expected an integer, got " + v.dump());
    const auto i = v.get<long long>();
    if (i < static_cast<long long>(std::numeric_limits<T>::min()) || i > static_cast<long long>(std::numeric_limits<T>::max()))
      key_error(source, key, "integer out of range");
    member = static_cast<T>(i);
  } else {
    static_assert(sizeof(T) == 0, "plan_config: add a JSON mapping for this field type");
  }
}

// Applies every key of `obj` to the visitor-owning struct `s`; names keys as prefix + key.
template <class S>
void apply_object(S& s, const json& obj, const std::string& source, const std::string& prefix) {
  if (!obj.is_object()) key_error(source, prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1), "expected an object");
  for (const auto& item : obj.items()) {
    const std::string key = item.key();
    const json& value = item.value();
    bool found = false;
    std::string known;
    s.for_each_field([&](const char* name, auto& member) {
      known += (known.empty() ? "" : ", ") + std::string(name);
      if (key == name) {
        found = true;
        assign(member, value, source, prefix + key);
      }
    });
    if (!found) key_error(source, prefix + key, "unknown key (known: " + known + ")");
  }
}

template <class S>
json to_object(S s) {  // by value: the visitors take non-const members
  json j = json::object();
  s.for_each_field([&](const char* name, auto& member) { j[name] = member; });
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
      apply_object(r.chomp, item.value(), source, "chomp.");
    } else if (key == "reactive") {
      apply_object(r.reactive, item.value(), source, "reactive.");
    } else if (key == "ompl") {
      apply_object(r.ompl, item.value(), source, "ompl.");
    } else if (key == "interactive") {
      apply_object(r.interactive, item.value(), source, "interactive.");
    } else {
      json one = json::object();
      one[key] = item.value();
      try {
        apply_object(r, one, source, "");
      } catch (const InvalidInput&) {
        bool known_top = false;
        std::string known = "chomp, reactive, ompl, interactive";
        PlanRequest probe;
        probe.for_each_field([&](const char* name, auto&) {
          known_top = known_top || key == name;
          known += std::string(", ") + name;
        });
        if (!known_top) key_error(source, key, "unknown key (known: " + known + ")");
        throw;
      }
    }
  }
  try {
    r.chomp.validate();
    r.reactive.validate();
    r.ompl.validate();
    if (!(r.interactive.update_period_s > 0)) throw InvalidInput("InteractiveConfig.update_period_s is out of range");
    if (r.interactive.chomp_iterations_per_update < 0) throw InvalidInput("InteractiveConfig.chomp_iterations_per_update is out of range");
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
  PlanRequest r = req;
  r.for_each_field([&](const char* name, auto& member) { j[name] = member; });
  return j.dump(indent);
}

}  // namespace idmp::plan
