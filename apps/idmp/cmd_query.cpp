// `idmp query MAPFILE --queries Q.csv --out ANSWERS.csv [--threads N]`: answers for a saved map.
#include <idmp/io/map_file.hpp>
#include <idmp/io/points_io.hpp>

#include <iostream>

#include "cli_args.hpp"
#include "commands.hpp"

int run_query_command(const std::vector<std::string>& args) {
  using namespace idmp::cli;
  const ParsedArgs a(args, "idmp query", {{"queries"}, {"out"}, {"threads"}}, {"MAPFILE"});
  if (a.help()) {
    std::cout << "usage: idmp query MAPFILE --queries Q.csv --out ANSWERS.csv [--threads N]\n"
                 "  ANSWERS.csv ends with signed_distance and observed (1 = seen by a camera, 0 = unknown;\n"
                 "  0 everywhere for a map without an observed-space record)\n";
    return 0;
  }
  const std::string queries = a.require("queries"), out = a.require("out");
  const auto threads = limit_threads(a.get_int("threads", 1, 4096));
  // Read the small inputs first so a typo fails before the (slower) map rebuild.
  const Eigen::Matrix3Xd Q = idmp::read_query_csv(queries);
  const idmp::LoadedMap map = idmp::load_map(a.positional(0));
  const auto field = idmp::map_snapshot(map);
  std::vector<double> d, g, v, sd;
  const double us = answer_queries(*field, Q, d, g, v, &sd);
  // A map without a record does not know what was seen: observed = 0 everywhere (unknown, the safe side).
  if (!map.observed->has_record())
    std::cerr << "idmp query: warning: " << a.positional(0)
              << " has no observed-space record (map file version < 3 or saved from bare points): observed = 0 "
                 "for every point\n";
  std::vector<std::uint8_t> observed(static_cast<std::size_t>(Q.cols()));
  map.observed->observed(Q, observed);
  idmp::write_answer_csv(out, Q, d, g, v, sd, observed, true);
  std::cerr << "idmp query: " << Q.cols() << " points in " << us / 1000.0 << " ms ("
            << (Q.cols() ? us / static_cast<double>(Q.cols()) : 0.0) << " us/point), map of "
            << field->num_training_points() << " training points\n";
  return 0;
}
