// `idmp config [--config FILE] [--resolution M]`: the effective configuration as JSON on stdout
// (defaults when no option is given), nothing else, so `idmp config > cfg.json` is a valid file.
#include <idmp/io/config_json.hpp>

#include <iostream>

#include "cli_args.hpp"
#include "cli_config.hpp"
#include "commands.hpp"

int run_config_command(const std::vector<std::string>& args) {
  using namespace idmp::cli;
  const ParsedArgs a(args, "idmp config", {{"config"}, {"resolution"}}, {});
  if (a.help()) {
    std::cout << "usage: idmp config [--config FILE.json] [--resolution M]\n"
                 "prints every configuration key with its value (defaults, or the effective config of\n"
                 "'idmp run --config FILE --resolution M') as JSON on stdout\n";
    return 0;
  }
  const auto cfg = idmp::cli::resolve_config(a.get("config"), a.get_double("resolution"));
  std::cout << idmp::config_to_json(cfg, 2) << "\n";
  return 0;
}
