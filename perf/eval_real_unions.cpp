// The pixel unions of perf/eval_real: the 5 mm reference and the per-resolution baselines, with an
// optional on-disk cache (the union pass dominates a run's time and does not depend on the mapper).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "eval_real_support.hpp"

namespace eval_real {
namespace {

constexpr std::size_t kChunkFrames = 8;  // frames read and voxelised in parallel per chunk
constexpr double kFilterVoxel_m = 0.05;  // --ref-min-frames counts frames per cell of this size
constexpr char kMagic[8] = {'I', 'D', 'M', 'P', 'E', 'V', 'U', '1'};

struct CacheHeader {
  char magic[8];
  std::uint64_t first, last, points, frames, valid_pixels;
  double voxel_m;
};

std::string cache_file(const std::string& dir, const idmp::SequenceReader& reader, std::size_t first, std::size_t last,
                       double voxel_m, std::uint32_t min_frames = 1) {
  // The folder name plus a hash of its absolute path: two sequences with the same folder name never share.
  std::filesystem::path p = std::filesystem::absolute(reader.path()).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();  // "DIR/" -> "DIR"
  const std::string abs = p.string();
  const std::string seq = p.filename().string() + "-" +
                          std::to_string(std::hash<std::string>{}(abs) % 1000000007ull);
  const auto um = static_cast<long long>(std::llround(voxel_m * 1e6));
  return dir + "/" + seq + "_" + std::to_string(first) + "-" + std::to_string(last) + "_" + std::to_string(um) + "um" +
         (min_frames > 1 ? "_min" + std::to_string(min_frames) + "frames" : std::string()) + ".bin";
}

bool load(const std::string& path, std::size_t first, std::size_t last, double voxel_m, Eigen::Matrix3Xd& pts,
          std::vector<double>& shares, std::size_t& valid_pixels) {
  std::ifstream in(path, std::ios::binary);
  CacheHeader h{};
  if (!in.read(reinterpret_cast<char*>(&h), sizeof h)) return false;
  if (std::memcmp(h.magic, kMagic, sizeof kMagic) != 0 || h.first != first || h.last != last || h.voxel_m != voxel_m ||
      h.frames != last - first)
    return false;
  pts.resize(3, static_cast<Eigen::Index>(h.points));
  shares.resize(h.frames);
  in.read(reinterpret_cast<char*>(pts.data()), static_cast<std::streamsize>(sizeof(double) * 3 * h.points));
  in.read(reinterpret_cast<char*>(shares.data()), static_cast<std::streamsize>(sizeof(double) * h.frames));
  valid_pixels = h.valid_pixels;
  return static_cast<bool>(in);
}

void save(const std::string& path, std::size_t first, std::size_t last, double voxel_m, const Eigen::Matrix3Xd& pts,
          const std::vector<double>& shares, std::size_t valid_pixels) {
  CacheHeader h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.first = first, h.last = last, h.points = static_cast<std::uint64_t>(pts.cols()), h.frames = shares.size();
  h.valid_pixels = valid_pixels, h.voxel_m = voxel_m;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(&h), sizeof h);
    out.write(reinterpret_cast<const char*>(pts.data()), static_cast<std::streamsize>(sizeof(double) * 3 * h.points));
    out.write(reinterpret_cast<const char*>(shares.data()), static_cast<std::streamsize>(sizeof(double) * h.frames));
    if (!out) throw std::runtime_error(tmp + ": cannot write the union cache");
  }
  std::filesystem::rename(tmp, path);  // atomic: a concurrent run never reads a half-written file
}

}  // namespace

PixelUnions pixel_unions(const idmp::SequenceReader& reader, std::size_t first, std::size_t last, double ref_voxel_m,
                         const std::vector<double>& resolutions_m, const std::string& cache_dir,
                         std::uint32_t ref_min_frames) {
  std::vector<double> voxels{ref_voxel_m};
  voxels.insert(voxels.end(), resolutions_m.begin(), resolutions_m.end());
  PixelUnions out;
  out.at_res.resize(resolutions_m.size());
  if (!cache_dir.empty()) {
    bool ok = true;
    for (std::size_t v = 0; v < voxels.size() && ok; ++v)
      ok = load(cache_file(cache_dir, reader, first, last, voxels[v], v == 0 ? ref_min_frames : 1), first, last, voxels[v], v == 0 ? out.ref : out.at_res[v - 1],
                out.valid_share, out.valid_pixels);
    if (ok) {
      out.from_cache = true;
      return out;
    }
  }

  const std::size_t n = last - first;
  if (ref_min_frames > 1) voxels.push_back(kFilterVoxel_m);  // last: frame counts for the reference filter
  std::vector<VoxelUnion> global;
  for (double v : voxels) global.emplace_back(v, v == ref_voxel_m ? std::size_t{1} << 22 : std::size_t{1} << 18);
  std::vector<std::vector<VoxelUnion>> local(kChunkFrames);  // per-frame unions, reused chunk after chunk
  for (auto& u : local)
    for (double v : voxels) u.emplace_back(v, v == ref_voxel_m ? std::size_t{1} << 18 : std::size_t{1} << 16);
  std::vector<std::size_t> valid(n, 0);
  out.valid_share.assign(n, 0.0);
  for (std::size_t c0 = first; c0 < last; c0 += kChunkFrames) {
    const std::size_t c1 = std::min(last, c0 + kChunkFrames);
    tbb::parallel_for(c0, c1, [&](std::size_t i) {
      const idmp::DepthFrame f = reader.frame(i).at(0);
      auto& u = local[i - c0];
      for (auto& v : u) v.clear();
      for_each_valid_point(f, [&](const Eigen::Vector3d& p) {
        for (auto& v : u) v.add(p);
      });
      valid[i - first] = count_valid(f);
      out.valid_share[i - first] = static_cast<double>(valid[i - first]) / static_cast<double>(f.depth.depth_m.size());
    });
    for (std::size_t i = c0; i < c1; ++i)
      for (std::size_t v = 0; v < voxels.size(); ++v) global[v].merge(local[i - c0][v]);
  }
  for (std::size_t x : valid) out.valid_pixels += x;
  out.ref = global[0].centroids();
  if (ref_min_frames > 1) {
    std::vector<Eigen::Index> keep;
    for (Eigen::Index j = 0; j < out.ref.cols(); ++j)
      if (global.back().frames_at(out.ref.col(j)) >= ref_min_frames) keep.push_back(j);
    out.ref = Eigen::Matrix3Xd(out.ref(Eigen::all, keep));
    voxels.pop_back();
  }
  for (std::size_t r = 0; r < resolutions_m.size(); ++r) out.at_res[r] = global[r + 1].centroids();
  if (!cache_dir.empty()) {
    std::filesystem::create_directories(cache_dir);
    for (std::size_t v = 0; v < voxels.size(); ++v)
      save(cache_file(cache_dir, reader, first, last, voxels[v], v == 0 ? ref_min_frames : 1), first, last, voxels[v], v == 0 ? out.ref : out.at_res[v - 1],
           out.valid_share, out.valid_pixels);
  }
  return out;
}

}  // namespace eval_real
