// Cost and memory of the observed-space record (issue 12 item 4), measured in the same run as the mapper
// it belongs to: `bench_observed SEQ [A:B] [RES_M]` maps frames A..B-1 at resolution RES_M and, on the
// same frames, times ObservedSpace::integrate alone (a second record fed the same frames and the same
// health flags as the mapper's). Prints medians and the share of the update. Not a Google Benchmark:
// the figure of interest is a ratio against the update it rides on, frame by frame.
#include <idmp/io/sequence_reader.hpp>
#include <idmp/mapper.hpp>
#include <idmp/observed_space.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "removal.hpp"

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_observed SEQ [A:B] [RES_M]\n");
    return 2;
  }
  const auto reader = idmp::SequenceReader::open(argv[1]);
  std::size_t a = 0, b = reader->num_frames();
  if (argc > 2) std::sscanf(argv[2], "%zu:%zu", &a, &b);
  b = std::min(b, reader->num_frames());
  const double res = argc > 3 ? std::stod(argv[3]) : 0.02;
  const idmp::MapperConfig cfg = idmp::MapperConfig{}.at_resolution(res);
  idmp::Mapper mapper(cfg);
  idmp::ObservedSpace alone(idmp::ObservedConfig::at_resolution(res, cfg.no_return_clear_range_m));
  std::vector<idmp::detail::FrameHealth> health(static_cast<std::size_t>(reader->num_cameras()));
  std::vector<double> update_ms, observed_ms;
  for (std::size_t i = a; i < b; ++i) {
    const std::vector<idmp::DepthFrame> frames = reader->frame(i);
    update_ms.push_back(mapper.update(frames).ms_total);
    std::vector<char> ok(frames.size());
    for (std::size_t c = 0; c < frames.size(); ++c)
      ok[c] = cfg.no_return_clear_range_m > 0 && health[c].admit(idmp::detail::valid_share(frames[c]));
    const auto t0 = std::chrono::steady_clock::now();
    alone.integrate(frames, ok);
    observed_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  const auto s = mapper.observed();
  const double u = median(update_ms), o = median(observed_ms);
  std::printf("frames %zu:%zu res %.3f m voxel %.3f m\n", a, b, res, s->voxel_m());
  std::printf("update_ms median %.2f mean %.2f (includes the record)\n", u, mean(update_ms));
  std::printf("observed_ms median %.3f mean %.3f max %.3f\n", o, mean(observed_ms),
              observed_ms.empty() ? 0.0 : *std::max_element(observed_ms.begin(), observed_ms.end()));
  std::printf("observed share of the update (median/median) %.2f %%\n", u > o ? 100.0 * o / (u - o) : 0.0);
  std::printf("record: %zu observed voxels (%.3f m^3), %zu bricks, %zu bytes; same as the mapper's: %s\n",
              s->num_observed_voxels(), static_cast<double>(s->num_observed_voxels()) * s->voxel_m() * s->voxel_m() * s->voxel_m(),
              s->num_bricks(), s->memory_bytes(), s->num_observed_voxels() == alone.snapshot()->num_observed_voxels() ? "yes" : "NO");
  return 0;
}
