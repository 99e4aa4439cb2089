// MapperConfig <-> JSON through the for_each_field visitors, so a field added to a config struct is
// serialised, parsed and printed by `idmp config` without touching this file.
#include <idmp/io/config_json.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>
#include <type_traits>

#include "file_check.hpp"

namespace idmp {

namespace {

using json = nlohmann::ordered_json;

template <class T>
json to_json_value(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return to_string(v);  // KernelType / CullMethod overloads
  } else {
    return v;
  }
}

[[noreturn]] void key_error(const std::string& source, const std::string& key, const std::string& what) {
  throw InvalidInput(source + ": key '" + key + "': " + what);
}

template <class T>
void assign(T& member, const json& v, const std::string& source, const std::string& key) {
  if constexpr (std::is_same_v<T, double>) {
    if (!v.is_number()) key_error(source, key, "expected a number, got " + v.dump());
    member = v.get<double>();
  } else if constexpr (std::is_same_v<T, int>) {
    if (!v.is_number_integer()) key_error(source, key, "expected an integer, got " + v.dump());
    const auto i = v.get<long long>();
    if (i < std::numeric_limits<int>::min() || i > std::numeric_limits<int>::max())
      key_error(source, key, "integer out of range");
    member = static_cast<int>(i);
  } else if constexpr (std::is_same_v<T, KernelType> || std::is_same_v<T, CullMethod>) {
    if (!v.is_string()) key_error(source, key, "expected a string, got " + v.dump());
    try {
      if constexpr (std::is_same_v<T, KernelType>) {
        member = kernel_from_string(v.get<std::string>());
      } else {
        member = cull_from_string(v.get<std::string>());
      }
    } catch (const InvalidInput& e) {
      key_error(source, key, e.what());
    }
  } else {
    static_assert(sizeof(T) == 0, "config_json: add a JSON mapping for this field type");
  }
}

// Applies every key of object `obj` to the visitor-owning struct `s`, naming keys as prefix + key.
template <class S>
void apply_object(S& s, const json& obj, const std::string& source, const std::string& prefix) {
  for (const auto& item : obj.items()) {
    // Named copies, not a structured binding: clang 14 cannot capture bindings in the lambda below.
    const std::string key = item.key();
    const json& value = item.value();
    if (prefix.empty() && key == "field") continue;  // the nested FieldConfig, handled by the caller
    bool found = false;
    std::string known;
    s.for_each_field([&](const char* name, auto& member) {
      known += (known.empty() ? "" : ", ") + std::string(name);
      if (key == name) {
        found = true;
        assign(member, value, source, prefix + key);
      }
    });
    if (!found) key_error(source, prefix + key, "unknown key (known: " + known + (prefix.empty() ? ", field" : "") + ")");
  }
}

}  // namespace

std::string config_to_json(const MapperConfig& cfg, int indent) {
  MapperConfig c = cfg;  // the visitors take non-const members
  json field = json::object();
  c.field.for_each_field([&](const char* name, auto& member) { field[name] = to_json_value(member); });
  json j = json::object();
  j["field"] = field;
  c.for_each_field([&](const char* name, auto& member) { j[name] = to_json_value(member); });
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
    if (!j["field"].is_object()) key_error(source, "field", "expected an object, got " + j["field"].dump());
    apply_object(cfg.field, j["field"], source, "field.");
  }
  apply_object(cfg, j, source, "");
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
