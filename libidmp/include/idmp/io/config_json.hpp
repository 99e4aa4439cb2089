#pragma once
// MapperConfig <-> JSON (docs/interfaces.md section 4). The key list comes from the for_each_field visitors
// of MapperConfig and FieldConfig, and the defaults from the structs themselves: nothing is repeated here.
//
// Shape (nested, mirroring the structs):
//   {"field": {"kernel": "se", "resolution_m": 0.02, ...},   FieldConfig keys
//    "eta_fuse_m": 0.01, ..., "pixel_stride": 1, "cull": "octree"}   MapperConfig keys
// Every key is optional. Enums are strings: kernel "se" | "matern32", cull "octree" | "embree".
// Doubles accept any JSON number, integers (pixel_stride) only integral numbers. Unknown keys, wrong
// types and bad enum strings are errors whose one-line message names the source and the key, e.g.
//   "my.json: key 'field.lenght_scale_m': unknown key".
//
// All functions are pure (no shared state): safe to call from any thread.
#include <idmp/mapper.hpp>

#include <string>

namespace idmp {

/// The whole config as a JSON object text (every key), indented by `indent` spaces (-1 = one line).
std::string config_to_json(const MapperConfig& cfg, int indent = 2);

/// Applies the keys present in `json_text` on top of `base` (absent keys keep base's values).
/// `source` names the input in errors (a file name). Throws InvalidInput on malformed JSON, unknown keys,
/// wrong types or invalid values; the result is validated with MapperConfig::validate().
MapperConfig config_from_json(const std::string& json_text, const std::string& source,
                              const MapperConfig& base = MapperConfig{});

/// Reads and applies a config file (see config_from_json); errors name the file.
MapperConfig config_from_file(const std::string& path, const MapperConfig& base = MapperConfig{});

}  // namespace idmp
