#pragma once
// The CLI's configuration rule: how `--config FILE` and `--resolution M` combine (shared by
// `idmp run` and `idmp config`). Pure function: safe from any thread.
#include <idmp/mapper.hpp>

#include <optional>
#include <string>

namespace idmp::cli {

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

}  // namespace idmp::cli
