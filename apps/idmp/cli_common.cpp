// Helpers shared by the idmp subcommands.
#include <idmp/mapper.hpp>

#include <chrono>

#include "commands.hpp"

namespace idmp::cli {

std::unique_ptr<tbb::global_control> limit_threads(std::optional<long> n) {
  if (!n) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(*n));
}

double answer_queries(const FieldSnapshot& field, const Eigen::Matrix3Xd& Q, std::vector<double>& d,
                      std::vector<double>& g, std::vector<double>& v, std::vector<double>* sd) {
  const auto n = static_cast<std::size_t>(Q.cols());
  d.assign(n, 0.0);
  g.assign(3 * n, 0.0);
  v.assign(n, 0.0);
  if (sd) sd->assign(n, 0.0);
  const auto t0 = std::chrono::steady_clock::now();
  field.query(Q, {d, g, v, sd ? std::span<double>(*sd) : std::span<double>()});
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace idmp::cli
