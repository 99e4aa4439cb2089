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

#include <optional>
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

/// The effective config of `idmp run --config FILE --resolution M`, precisely:
///   1. start from the built-in defaults MapperConfig{};
///   2. if resolution_m is set, apply at_resolution(M): resolution_m = M and every length derived from
///      the resolution (field length scale, leaf size, margin, min spacing; mapper thresholds) scales
///      by M / default resolution;
///   3. apply the keys present in the config file (if any) on top, so explicitly written keys keep
///      their written values while the keys the file omits stay derived from M;
///   4. if resolution_m is set, field.resolution_m = M even if the file names another (the flag wins).
/// Note: a file dumped with `idmp config` names every key, which pins them all; keep only the keys
/// you mean to fix.
MapperConfig resolve_config(const std::optional<std::string>& config_path, std::optional<double> resolution_m);

}  // namespace idmp
