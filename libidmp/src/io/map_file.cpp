// Map file save/load (format in idmp/io/map_file.hpp). The whole file is hashed so a flipped bit
// anywhere is reported instead of silently producing a different map.
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

#include "atomic_write.hpp"
#include "file_check.hpp"

namespace idmp {

static_assert(std::endian::native == std::endian::little, "map_file: big-endian hosts need byte swapping");

namespace {

constexpr char kMagic[8] = {'I', 'D', 'M', 'P', 'M', 'A', 'P', '\0'};
constexpr std::size_t kHeaderBytes = 24;  // magic + version + reserved + config length

std::uint64_t fnv1a64(const unsigned char* p, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

template <class T>
void put(std::vector<unsigned char>& buf, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  buf.insert(buf.end(), p, p + sizeof(T));
}

template <class T>
T get(const std::vector<unsigned char>& buf, std::size_t at) {
  T v;
  std::memcpy(&v, buf.data() + at, sizeof(T));
  return v;
}

constexpr std::size_t kObservedHeaderBytes = 24;  // flag + reserved + voxel + brick count
constexpr std::size_t kBrickBytes = 12 + 8 * ObservedBrick::kSide;

void put_observed(std::vector<unsigned char>& buf, const ObservedSnapshot* obs) {
  put(buf, std::uint32_t{obs ? 1u : 0u});
  put(buf, std::uint32_t{0});
  put(buf, obs ? obs->voxel_m() : 0.0);
  put(buf, static_cast<std::uint64_t>(obs ? obs->num_bricks() : 0));
  if (!obs) return;
  // Sorted by key: the same record always gives the same bytes (hash-map order is not stable).
  std::vector<std::pair<CellKey, const ObservedBrick*>> bricks;
  for (const auto& [k, b] : obs->bricks()) bricks.emplace_back(k, b.get());
  std::sort(bricks.begin(), bricks.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [k, b] : bricks) {
    put(buf, k.x), put(buf, k.y), put(buf, k.z);
    for (std::uint64_t w : b->bits) put(buf, w);
  }
}

// Parses the record at [at, end); throws via bad() on an inconsistent section.
template <class Bad>
std::shared_ptr<const ObservedSnapshot> get_observed(const std::vector<unsigned char>& buf, std::size_t at, std::size_t end,
                                                     double default_voxel_m, Bad bad) {
  if (end - at < kObservedHeaderBytes) throw bad("truncated map file (observed record)");
  const auto flag = get<std::uint32_t>(buf, at);
  const auto voxel_m = get<double>(buf, at + 8);
  const auto n = get<std::uint64_t>(buf, at + 16);
  if (flag > 1) throw bad("observed record flag " + std::to_string(flag) + " is invalid (corrupted)");
  if (n > (end - at - kObservedHeaderBytes) / kBrickBytes || kObservedHeaderBytes + n * kBrickBytes != end - at)
    throw bad("truncated map file (observed record)");
  if (flag == 0) {
    if (n != 0) throw bad("observed record: bricks without a record (corrupted)");
    return std::make_shared<const ObservedSnapshot>(default_voxel_m, ObservedSnapshot::BrickMap{}, false);
  }
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) throw bad("observed record: voxel size " + std::to_string(voxel_m) + " is invalid");
  ObservedSnapshot::BrickMap bricks;
  for (std::size_t i = 0, p = at + kObservedHeaderBytes; i < n; ++i, p += kBrickBytes) {
    const CellKey k{get<std::int32_t>(buf, p), get<std::int32_t>(buf, p + 4), get<std::int32_t>(buf, p + 8)};
    auto b = std::make_shared<ObservedBrick>();
    for (int w = 0; w < ObservedBrick::kSide; ++w) b->bits[static_cast<std::size_t>(w)] = get<std::uint64_t>(buf, p + 12 + 8 * w);
    if (!bricks.emplace(k, std::move(b)).second) throw bad("observed record: duplicate brick (corrupted)");
  }
  return std::make_shared<const ObservedSnapshot>(voxel_m, std::move(bricks), true);
}

}  // namespace

void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W) {
  save_map(path, cfg, points_W, Eigen::Matrix3Xd::Zero(3, points_W.cols()));
}

void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W,
              const Eigen::Matrix3Xd& normals_W) {
  save_map(path, cfg, points_W, normals_W, nullptr);
}

void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W,
              const Eigen::Matrix3Xd& normals_W, const ObservedSnapshot* observed) {
  require_finite(points_W, "save_map: points_W");
  if (normals_W.cols() != points_W.cols())
    throw InvalidInput("save_map: " + std::to_string(points_W.cols()) + " points but " +
                       std::to_string(normals_W.cols()) + " normals");
  require_finite(normals_W, "save_map: normals_W");
  const std::string json = config_to_json(cfg, -1);
  std::vector<unsigned char> buf;
  buf.reserve(kHeaderBytes + json.size() + 16 + 24 * static_cast<std::size_t>(points_W.cols()));
  buf.insert(buf.end(), kMagic, kMagic + 8);
  put(buf, kMapFileVersion);
  put(buf, std::uint32_t{0});
  put(buf, static_cast<std::uint64_t>(json.size()));
  buf.insert(buf.end(), json.begin(), json.end());
  put(buf, static_cast<std::uint64_t>(points_W.cols()));
  const auto* pts = reinterpret_cast<const unsigned char*>(points_W.data());  // column-major = x y z per point
  buf.insert(buf.end(), pts, pts + 24 * static_cast<std::size_t>(points_W.cols()));
  const Eigen::Matrix3Xf nf = normals_W.cast<float>();
  const auto* nrm = reinterpret_cast<const unsigned char*>(nf.data());
  buf.insert(buf.end(), nrm, nrm + 12 * static_cast<std::size_t>(nf.cols()));
  put_observed(buf, observed && observed->has_record() ? observed : nullptr);
  put(buf, fnv1a64(buf.data(), buf.size()));

  io_detail::write_bytes_atomic(path, buf.data(), buf.size());
}

LoadedMap load_map(const std::string& path) {
  // Type, size and header are checked before anything large is read, so a directory, /dev/zero or a
  // multi-GB file of another kind fails at once instead of being pulled into memory.
  const std::uintmax_t file_size = io_detail::require_regular_file(path, "map file");
  auto bad = [&](const std::string& what) { return InvalidInput(path + ": " + what); };
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path + ": cannot open map file");
  std::vector<unsigned char> buf(static_cast<std::size_t>(std::min<std::uintmax_t>(file_size, kHeaderBytes)));
  in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  if (buf.size() < 8 || std::memcmp(buf.data(), kMagic, 8) != 0) throw bad("not an idmp map file (bad magic)");
  if (buf.size() < kHeaderBytes) throw bad("truncated map file (header)");
  const auto version = get<std::uint32_t>(buf, 8);
  if (version < 1 || version > kMapFileVersion)
    throw bad("unsupported map file version " + std::to_string(version) + " (this build reads 1 to " +
              std::to_string(kMapFileVersion) + ")");
  const std::size_t per_point = version >= 2 ? 36 : 24;
  const auto json_len = get<std::uint64_t>(buf, 16);
  // Sizes are checked against the file length before use, so a corrupted length cannot over-read.
  if (json_len > file_size || kHeaderBytes + json_len + 8 > file_size) throw bad("truncated map file (config)");
  if (json_len > io_detail::kMaxJsonFileBytes) throw bad("embedded config length " + std::to_string(json_len) + " is implausible (corrupted)");
  buf.resize(static_cast<std::size_t>(file_size));
  in.read(reinterpret_cast<char*>(buf.data() + kHeaderBytes), static_cast<std::streamsize>(file_size - kHeaderBytes));
  if (static_cast<std::uintmax_t>(in.gcount()) != file_size - kHeaderBytes) throw bad("cannot read map file (I/O error)");
  const std::size_t n_at = kHeaderBytes + json_len;
  const auto n = get<std::uint64_t>(buf, n_at);
  const std::size_t remaining = buf.size() - n_at - 8;
  if (n > remaining / per_point || per_point * n + 8 > remaining) throw bad("truncated map file (points)");
  const std::size_t rec_at = n_at + 8 + per_point * n;
  std::size_t end = rec_at;
  if (version >= 3) {  // the record's length, from its brick count (bounded by the file before use)
    if (buf.size() < rec_at + kObservedHeaderBytes + 8) throw bad("truncated map file (observed record)");
    const auto bricks = get<std::uint64_t>(buf, rec_at + 16);
    if (bricks > (buf.size() - rec_at - kObservedHeaderBytes - 8) / kBrickBytes) throw bad("truncated map file (observed record)");
    end = rec_at + kObservedHeaderBytes + static_cast<std::size_t>(bricks) * kBrickBytes;
  }
  if (end + 8 != buf.size()) throw bad("trailing bytes after the map (corrupted)");
  if (get<std::uint64_t>(buf, end) != fnv1a64(buf.data(), end)) throw bad("checksum mismatch (corrupted map file)");

  LoadedMap m;
  const std::string json(reinterpret_cast<const char*>(buf.data() + kHeaderBytes), json_len);
  m.config = config_from_json(json, path + " (embedded config)");
  const double default_voxel_m = ObservedConfig::kVoxelRatio * m.config.field.resolution_m;
  m.observed = version >= 3 ? get_observed(buf, rec_at, end, default_voxel_m, bad)
                            : std::make_shared<const ObservedSnapshot>(default_voxel_m, ObservedSnapshot::BrickMap{}, false);
  m.points_W.resize(3, static_cast<Eigen::Index>(n));
  if (n > 0) std::memcpy(m.points_W.data(), buf.data() + n_at + 8, 24 * n);
  require_finite(m.points_W, (path + ": points").c_str());
  m.normals_W = Eigen::Matrix3Xd::Zero(3, static_cast<Eigen::Index>(n));
  if (version >= 2 && n > 0) {
    Eigen::Matrix3Xf nf(3, static_cast<Eigen::Index>(n));
    std::memcpy(nf.data(), buf.data() + n_at + 8 + 24 * n, 12 * n);
    m.normals_W = nf.cast<double>();
    require_finite(m.normals_W, (path + ": normals").c_str());
  }
  return m;
}

}  // namespace idmp
