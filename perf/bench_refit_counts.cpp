// Load-independent counts of the mapper's refit (issue 13 item 1): maps a sequence and prints, per
// run, the median and total of UpdateStats::refit_leaves (leaves fitted per update) and the median stage
// times. Lets refit_move_tol_m be compared without timing noise (the machine is shared).
//   bench_refit_counts SEQ RES_M FIRST:END THREADS [TOL_M ...]   (no TOL_M: the default of the resolution)
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "idmp/io/sequence_reader.hpp"
#include "idmp/mapper.hpp"

using namespace idmp;

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void run(const SequenceReader& reader, std::size_t first, std::size_t end, const MapperConfig& cfg) {
  Mapper m(cfg);
  std::vector<double> leaves, ff, query, refit, total;
  double sum_leaves = 0;
  for (std::size_t i = first; i < end; ++i) {
    const std::vector<DepthFrame> frames = reader.frame(i);
    const UpdateStats st = m.update(frames);
    if (i == first) continue;  // the first update fits the whole map
    leaves.push_back(static_cast<double>(st.refit_leaves));
    sum_leaves += static_cast<double>(st.refit_leaves);
    ff.push_back(st.ms_frustum_field), query.push_back(st.ms_query), refit.push_back(st.ms_refit);
    total.push_back(st.ms_total);
  }
  std::printf("tol_m %.5f  refit_leaves median %.0f total %.0f  train_points %zu  ms median: ff %.2f query %.2f "
              "refit %.2f total %.2f\n",
              cfg.field.refit_move_tol_m, median(leaves), sum_leaves,
              static_cast<std::size_t>(m.training_points().cols()), median(ff), median(query), median(refit),
              median(total));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s SEQ RES_M FIRST:END THREADS [TOL_M ...]\n", argv[0]);
    return 2;
  }
  try {
    auto reader = SequenceReader::open(argv[1], "auto");
    const double res = std::atof(argv[2]);
    const std::string range = argv[3];
    const std::size_t colon = range.find(':');
    const std::size_t first = std::stoul(range.substr(0, colon));
    const std::size_t end = std::min<std::size_t>(std::stoul(range.substr(colon + 1)), reader->num_frames());
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(std::atoi(argv[4])));
    const MapperConfig base = MapperConfig{}.at_resolution(res);
    if (argc == 5) run(*reader, first, end, base);
    for (int a = 5; a < argc; ++a) {
      MapperConfig cfg = base;
      cfg.field.refit_move_tol_m = std::atof(argv[a]);
      run(*reader, first, end, cfg);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
