#pragma once
// Private helper of the config readers (io/config_json.cpp here, plan_config.cpp in libplan): a struct
// with a for_each_field visitor to and from a JSON object, with one-line errors naming the source and
// the key. Header-only and not installed (it needs nlohmann_json, which no installed header does).
#include <nlohmann/json.hpp>

#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>

#include "idmp/types.hpp"

namespace idmp::io_detail {

using ordered_json = nlohmann::ordered_json;

[[noreturn]] inline void json_key_error(const std::string& source, const std::string& key, const std::string& what) {
  throw InvalidInput(source + ": key '" + key + "': " + what);
}

/// The enum parser of a struct without enum fields. A parser is callable as parse(text, member): it
/// sets the enum member from its name or throws InvalidInput.
struct NoEnums {};

template <class T, class EnumParser>
void assign_json(T& member, const ordered_json& v, const std::string& source, const std::string& key,
                 const EnumParser& parse) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) json_key_error(source, key, "expected true or false, got " + v.dump());
    member = v.get<bool>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (!v.is_number()) json_key_error(source, key, "expected a number, got " + v.dump());
    member = v.get<double>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) json_key_error(source, key, "expected an integer, got " + v.dump());
    const auto i = v.get<long long>();
    if (i < static_cast<long long>(std::numeric_limits<T>::min()) || i > static_cast<long long>(std::numeric_limits<T>::max()))
      json_key_error(source, key, "integer out of range");
    member = static_cast<T>(i);
  } else if constexpr (std::is_enum_v<T> && std::is_invocable_v<const EnumParser&, const std::string&, T&>) {
    if (!v.is_string()) json_key_error(source, key, "expected a string, got " + v.dump());
    try {
      parse(v.get<std::string>(), member);
    } catch (const InvalidInput& e) {
      json_key_error(source, key, e.what());
    }
  } else {
    static_assert(sizeof(T) == 0, "json_visit: add a JSON mapping for this field type");
  }
}

/// Applies every key of `obj` to the visitor-owning struct `s`, naming keys prefix + key. An unknown
/// key throws, listing the known ones. `nested`: keys the caller handles itself (nested objects): they
/// are skipped here and listed as known.
template <class S, class EnumParser = NoEnums>
void apply_json_object(S& s, const ordered_json& obj, const std::string& source, const std::string& prefix,
                       std::initializer_list<const char*> nested = {}, const EnumParser& parse = {}) {
  if (!obj.is_object())
    json_key_error(source, prefix.empty() ? "(top level)" : prefix.substr(0, prefix.size() - 1), "expected an object");
  for (const auto& item : obj.items()) {
    // Named copies, not a structured binding: clang 14 cannot capture bindings in the lambda below.
    const std::string key = item.key();
    const ordered_json& value = item.value();
    bool skip = false;
    for (const char* n : nested) skip = skip || key == n;
    if (skip) continue;
    bool found = false;
    std::string known;
    s.for_each_field([&](const char* name, auto& member) {
      known += (known.empty() ? "" : ", ") + std::string(name);
      if (key == name) {
        found = true;
        assign_json(member, value, source, prefix + key, parse);
      }
    });
    for (const char* n : nested) known += std::string(", ") + n;
    if (!found) json_key_error(source, prefix + key, "unknown key (known: " + known + ")");
  }
}

/// Adds every field of `s` to the object `j` (enums by their to_string name). By value: the visitors
/// take non-const members.
template <class S>
void put_json_fields(ordered_json& j, S s) {
  s.for_each_field([&](const char* name, auto& member) {
    if constexpr (std::is_enum_v<std::remove_cvref_t<decltype(member)>>) {
      j[name] = to_string(member);  // found by argument-dependent lookup (KernelType, CullMethod)
    } else {
      j[name] = member;
    }
  });
}

}  // namespace idmp::io_detail
