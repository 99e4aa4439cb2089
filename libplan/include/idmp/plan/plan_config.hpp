#pragma once
// Planner configuration as JSON (`idmp plan --config PLAN.json`), through the for_each_field visitors
// of ChompConfig, ReactiveConfig, OmplConfig, InteractiveConfig and PlanRequest, so a field added to a
// config struct is read and written without touching this file. Free functions, no state.
#include <string>

#include "idmp/plan/planner.hpp"

namespace idmp::plan {

/// Sets the keys of `text` on `req`: {"chomp": {...}, "reactive": {...}, "ompl": {...},
/// "interactive": {...}, "reactive_max_steps": N}. Keys not given keep their values. An unknown key,
/// a wrong type or malformed JSON throws InvalidInput with one line naming `source` and the key; the
/// resulting configs are validated (naming the bad field).
void apply_plan_config_json(PlanRequest& req, const std::string& text, const std::string& source);
/// Reads the file and applies it; an unreadable file throws InvalidInput naming it.
void load_plan_config_file(PlanRequest& req, const std::string& path);
/// Every planner key of `req` with its value, as the JSON object apply_plan_config_json reads.
std::string plan_config_to_json(const PlanRequest& req, int indent = 2);

}  // namespace idmp::plan
