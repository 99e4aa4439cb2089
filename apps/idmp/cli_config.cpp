// resolve_config (cli_config.hpp): defaults, then --resolution, then the file, then the flag again.
#include "cli_config.hpp"

#include <idmp/io/config_json.hpp>

namespace idmp::cli {

MapperConfig resolve_config(const std::optional<std::string>& config_path, std::optional<double> resolution_m) {
  MapperConfig cfg{};
  if (resolution_m) {
    try {
      cfg = cfg.at_resolution(*resolution_m);
    } catch (const InvalidInput& e) {
      throw InvalidInput(std::string("--resolution: ") + e.what());
    }
  }
  if (config_path) cfg = config_from_file(*config_path, cfg);
  if (resolution_m) cfg.field.resolution_m = *resolution_m;
  try {
    cfg.validate();
  } catch (const InvalidInput& e) {  // only a --resolution / --config combination gets here
    throw InvalidInput("--resolution with " + config_path.value_or("the defaults") + ": " + e.what());
  }
  return cfg;
}

}  // namespace idmp::cli
