// MapperConfig <-> JSON through the for_each_field visitors, so a field added to a config struct is
// serialised, parsed and printed by `idmp config` without touching this file.
#include <idmp/io/config_json.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>

#include "file_check.hpp"
#include "json_visit.hpp"

namespace idmp {

namespace {

using json = nlohmann::ordered_json;
using io_detail::json_key_error;

// The config's enum fields from their names (kernel_from_string / cull_from_string name the bad value).
struct ParseEnum {
  void operator()(const std::string& s, KernelType& k) const { k = kernel_from_string(s); }
  void operator()(const std::string& s, CullMethod& c) const { c = cull_from_string(s); }
};

}  // namespace

std::string config_to_json(const MapperConfig& cfg, int indent) {
  json j = json::object();
  j["field"] = json::object();
  io_detail::put_json_fields(j["field"], cfg.field);
  io_detail::put_json_fields(j, cfg);
  return j.dump(indent);
}

MapperConfig config_from_json(const std::string& json_text, const std::string& source, const MapperConfig& base) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::parse_error& e) {
    const auto upto = json_text.substr(0, std::min<std::size_t>(e.byte, json_text.size()));
    const auto line = 1 + std::count(upto.begin(), upto.end(), '\n');
    throw InvalidInput(source + ":" + std::to_string(line) + ": invalid JSON");
  } catch (const json::exception& e) {  // e.g. out_of_range 406: a number that overflows a double
    throw InvalidInput(source + ": invalid JSON value (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw InvalidInput(source + ": expected a JSON object {...}");
  MapperConfig cfg = base;
  if (j.contains("field")) {
    if (!j["field"].is_object()) json_key_error(source, "field", "expected an object, got " + j["field"].dump());
    io_detail::apply_json_object(cfg.field, j["field"], source, "field.", {}, ParseEnum{});
  }
  io_detail::apply_json_object(cfg, j, source, "", {"field"}, ParseEnum{});
  try {
    cfg.validate();
  } catch (const InvalidInput& e) {
    throw InvalidInput(source + ": " + e.what());
  }
  return cfg;
}

MapperConfig config_from_file(const std::string& path, const MapperConfig& base) {
  return config_from_json(io_detail::read_small_file(path, "config file", io_detail::kMaxJsonFileBytes), path, base);
}

}  // namespace idmp
