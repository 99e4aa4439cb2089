// Fusion places each voxel's point at the running mean of that voxel's per-frame centroids, so after
// many views the map's points are as good a surface sample as a voxel union of every pixel. Checked on
// exact depth from a moving camera (the sampling phase changes each frame): the exact nearest-point
// distance over the map's own points must match the one over the union's centroids, both scored against
// the scene's analytic distance. Fusing along the Frustum Field's gradient instead left it 1.8x worse on
// the Replica office (perf/RESULTS.md section 25).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <unordered_map>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

namespace idmp {
namespace {
using test::at;
using test::camera;

// One centroid per voxel of every valid pixel of every frame (the plain voxel union).
class PixelUnion {
 public:
  explicit PixelUnion(double voxel_m) : voxel_m_(voxel_m) {}
  void add(const DepthFrame& f) {
    const auto& K = f.intrinsics;
    for (int v = 0; v < f.depth.height; ++v)
      for (int u = 0; u < f.depth.width; ++u) {
        const double z = f.depth.at(u, v);
        if (!(z > K.depth_min_m && z < K.depth_max_m)) continue;
        const Eigen::Vector3d p = f.T_W_C * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
        const Eigen::Vector3d c = (p / voxel_m_).array().floor();
        const CellKey k{static_cast<int>(c.x()), static_cast<int>(c.y()), static_cast<int>(c.z())};
        auto it = sums_.try_emplace(k, Eigen::Vector3d::Zero(), 0.0).first;
        it->second.first += p, it->second.second += 1;
      }
  }
  std::size_t voxels() const { return sums_.size(); }
  Eigen::Matrix3Xd centroids() const {
    Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(sums_.size()));
    Eigen::Index i = 0;
    for (const auto& [k, s] : sums_) P.col(i++) = s.first / s.second;
    return P;
  }

 private:
  double voxel_m_;
  std::unordered_map<CellKey, std::pair<Eigen::Vector3d, double>, CellKeyHash> sums_;
};

double rms_nearest_error(const Eigen::Matrix3Xd& P, const Eigen::Matrix3Xd& Q, const std::vector<double>& exact_m) {
  double sq = 0;
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    const double d = (P.colwise() - Q.col(i)).colwise().norm().minCoeff();
    sq += (d - exact_m[static_cast<std::size_t>(i)]) * (d - exact_m[static_cast<std::size_t>(i)]);
  }
  return std::sqrt(sq / static_cast<double>(Q.cols()));
}

// Adds a camera circling the scene once per frame by step_rad (step keyframes at t = frame): every frame
// samples each voxel at a different pixel phase.
void add_circling_camera(sim::Scenario& sc, sim::SimCamera cam, double step_rad, double radius_m, double height_m) {
  std::vector<sim::Keyframe> keys;
  for (int k = 0; k < sc.frames; ++k) {
    const double a = step_rad * k;
    keys.push_back({static_cast<double>(k), sim::look_at({radius_m * std::cos(a), radius_m * std::sin(a), height_m}, {0, 0, 0.1})});
  }
  cam.motion = sim::Motion::keyframed(keys, sim::Motion::Interpolation::Step);
  sc.cameras.push_back(cam);
}

TEST(MapperFusion, PointsConvergeToTheVoxelUnionOfEveryPixel) {
  sim::Scenario sc;
  sc.frames = 24;
  sc.dt_s = 1.0;
  sc.objects.push_back({"floor", sim::PlaneShape{0.7, 0.7}, sim::Motion::fixed(at({0, 0, 0.013}))});
  sc.objects.push_back({"ball", sim::SphereShape{0.17}, sim::Motion::fixed(at({0.05, 0.1, 0.2}))});
  sc.objects.push_back({"box", sim::BoxShape{{0.12, 0.08, 0.1}}, sim::Motion::fixed(at({-0.3, -0.15, 0.113}))});
  add_circling_camera(sc, camera({1, 0, 1}, {0, 0, 0}, 0.0, 3), 0.26, 1.1, 0.9);
  sim::Simulator s(sc);

  MapperConfig cfg;  // defaults: 2 cm
  Mapper m(cfg);
  PixelUnion uni(cfg.field.resolution_m);
  for (int f = 0; f < sc.frames; ++f) {
    const auto frames = s.render_all(f);
    m.update(frames);
    uni.add(frames[0]);
  }
  // Queries 1-6 cm off the surfaces the camera saw (along rays of the last frame, a seeded subset).
  std::mt19937 rng(5);
  const DepthFrame last = s.render_all(sc.frames - 1)[0];
  std::uniform_int_distribution<int> pu(0, last.depth.width - 1), pv(0, last.depth.height - 1);
  std::uniform_real_distribution<double> back(0.01, 0.06);
  std::vector<Eigen::Vector3d> q;
  while (q.size() < 400) {
    const int u = pu(rng), v = pv(rng);
    const double z = last.depth.at(u, v);
    if (!(z > 0)) continue;
    const Eigen::Vector3d ray = Eigen::Vector3d((u - last.intrinsics.cx) / last.intrinsics.fx, (v - last.intrinsics.cy) / last.intrinsics.fy, 1);
    q.push_back(last.T_W_C * (ray * (z - back(rng) * ray.norm())));
  }
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) Q.col(static_cast<Eigen::Index>(i)) = q[i];
  std::vector<double> exact(q.size()), grad(3 * q.size());
  s.ground_truth(sc.frames - 1, Q, exact, grad);

  const double map_err = rms_nearest_error(m.training_points(), Q, exact);
  const double union_err = rms_nearest_error(uni.centroids(), Q, exact);
  std::printf("nearest-point RMS error: map %.2f mm (%td points), voxel union %.2f mm (%td voxels)\n", 1e3 * map_err,
              m.training_points().cols(), 1e3 * union_err, uni.centroids().cols());
  EXPECT_LT(map_err, 1.06 * union_err);  // gradient fusion: 1.12x
  // The field interpolates between the points: closer to the exact distance than the nearest point.
  std::vector<double> d(q.size());
  m.snapshot()->query(Q, {d, {}, {}});
  double sq = 0;
  for (std::size_t i = 0; i < q.size(); ++i) sq += (d[i] - exact[i]) * (d[i] - exact[i]);
  const double field_err = std::sqrt(sq / static_cast<double>(q.size()));
  std::printf("field RMS error %.2f mm\n", 1e3 * field_err);
  EXPECT_LT(field_err, 0.7 * union_err);  // the GP interpolates between points (gradient fusion: 0.78x)
}

// Share of the union's voxels that hold a map point (the point lies inside the voxel).
double voxels_held(const Eigen::Matrix3Xd& map_W, const Eigen::Matrix3Xd& union_W, double voxel_m) {
  auto key = [voxel_m](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = (p / voxel_m).array().floor();
    return CellKey{static_cast<int>(c.x()), static_cast<int>(c.y()), static_cast<int>(c.z())};
  };
  std::unordered_map<CellKey, char, CellKeyHash> held;
  for (Eigen::Index i = 0; i < map_W.cols(); ++i) held[key(map_W.col(i))] = 1;
  std::size_t hit = 0;
  for (Eigen::Index i = 0; i < union_W.cols(); ++i) hit += held.count(key(union_W.col(i)));
  return static_cast<double>(hit) / static_cast<double>(union_W.cols());
}

// Every observed surface voxel holds a training point (issue 11 item 2), on a noisy static scene seen
// from a circling camera: a box and a ball on a floor, 2 mm + range-squared noise. Until session 6 a
// sample whose voxel was empty joined a point of the neighbouring voxel within the fusion band along
// its normal, and pulls of such samples moved points out of their voxels: 7-Scenes kept 86% of the
// observed voxels (perf/RESULTS.md section 30).
TEST(MapperFusion, EveryObservedSurfaceVoxelHoldsAPoint) {
  sim::Scenario sc;
  sc.frames = 16;
  sc.dt_s = 1.0;
  sc.objects.push_back({"floor", sim::PlaneShape{0.7, 0.7}, sim::Motion::fixed(at({0, 0, 0.004}))});
  sc.objects.push_back({"ball", sim::SphereShape{0.15}, sim::Motion::fixed(at({0.1, 0.1, 0.15}))});
  sc.objects.push_back({"box", sim::BoxShape{{0.14, 0.1, 0.12}}, sim::Motion::fixed(at({-0.25, -0.15, 0.124}))});
  sim::SimCamera cam = camera({1, 0, 1}, {0, 0, 0}, 0.002, 11);
  cam.noise_sigma_per_m2 = 0.0015;
  add_circling_camera(sc, cam, 0.4, 1.2, 1.0);
  sim::Simulator s(sc);
  MapperConfig cfg;  // defaults: 2 cm, Kinect noise model (3 sigma within a voxel up to 2 m)
  Mapper m(cfg);
  PixelUnion uni(cfg.field.resolution_m);
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < sc.frames; ++f) {
    const auto frames = s.render_all(f);
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
    uni.add(frames[0]);
  }
  const double cov = voxels_held(m.training_points(), uni.centroids(), cfg.field.resolution_m);
  std::printf("%.2f%% of %zu union voxels; %td training points; removed %zu of %zu\n", 100 * cov, uni.voxels(),
              m.training_points().cols(), removed, inserted);
  EXPECT_GE(cov, 0.99);  // session 6's rule: 96.4%
}

// On a noisy floor the samples of one frame spread over the neighbouring voxel layers, and the map keeps
// a point per observed layer, as the voxel union of the pixels does (the real-data reference scores such
// a map best, perf/RESULTS.md sections 25, 30). Repeated views must not push the points farther out than
// that union's centroids: fusion is a running mean of each voxel's own per-frame centroids. Measured with
// the floor in the middle of a voxel layer and on a voxel border (z = 0, the common world frame).
TEST(MapperFusion, RepeatedNoisyViewsAreNoThickerThanThePixelUnion) {
  for (double z : {0.01, 0.0}) {
    sim::Scenario sc;
    sc.frames = 15;
    sc.objects.push_back({"floor", sim::PlaneShape{0.8, 0.8}, sim::Motion::fixed(at({0, 0, z}))});
    sc.cameras.push_back(camera({0, -0.2, 1.0 + z}, {0, 0, z}, 0.006, 9));
    sim::Simulator s(sc);
    MapperConfig cfg;
    cfg.depth_noise_m_per_m2 = 0.006;  // the sensor's model: 6 mm at 1 m (the default is a Kinect's 1.5 mm)
    Mapper m(cfg);
    PixelUnion uni(cfg.field.resolution_m);
    for (int f = 0; f < sc.frames; ++f) {
      const auto frames = s.render_all(f);
      m.update(frames);
      uni.add(frames[0]);
    }
    const double map_z = (m.training_points().row(2).array() - z).abs().mean();
    const double union_z = (uni.centroids().row(2).array() - z).abs().mean();
    std::printf("floor at z = %.0f mm: mean |z| map %.2f mm (%td points), pixel union %.2f mm (%zu voxels)\n", 1e3 * z,
                1e3 * map_z, m.training_points().cols(), 1e3 * union_z, uni.voxels());
    EXPECT_LE(map_z, union_z) << z;
    EXPECT_LT(map_z, 2 * 0.006) << z;  // within two sigma of the surface on average
  }
}

// A static floor 3 m away with range-squared depth noise (sigma ~1.5 cm, close to the 2 cm resolution).
// Within a voxel of noise every observed voxel keeps its point; beyond, samples within 3 sigma along their
// ray of a mapped point count as that surface, so the map stays well below the pixel union's noise slab,
// stops growing (no layer after layer), and noise removes nothing.
TEST(MapperFusion, StaticNoisySurfaceAtRangeDoesNotGrowTheMap) {
  sim::Scenario sc;
  sc.frames = 30;
  sc.objects.push_back({"floor", sim::PlaneShape{1.5, 1.5}, sim::Motion::fixed(at({0, 0, 0}))});
  sim::SimCamera cam = camera({0, -2.0, 2.2}, {0, 0, 0}, 0.001, 21);
  cam.noise_sigma_per_m2 = 0.0015;
  sc.cameras.push_back(cam);
  sim::Simulator s(sc);
  Mapper m;
  PixelUnion uni(m.config().field.resolution_m);
  std::size_t removed = 0;
  Eigen::Index first = 0, mid = 0;
  for (int f = 0; f < sc.frames; ++f) {
    const auto frames = s.render_all(f);
    removed += m.update(frames).removed;
    uni.add(frames[0]);
    if (f == 0) first = m.training_points().cols();
    if (f == 19) mid = m.training_points().cols();
  }
  const auto last = m.training_points().cols();
  std::printf("noisy floor at 3 m: %ld training points after 1 frame, %ld after 20, %ld after %d (pixel union: %zu "
              "voxels), %zu removed\n", static_cast<long>(first), static_cast<long>(mid), static_cast<long>(last), sc.frames,
              uni.voxels(), removed);
  EXPECT_LT(static_cast<double>(last), 0.6 * static_cast<double>(uni.voxels()));
  EXPECT_LT(static_cast<double>(last - mid), 0.05 * static_cast<double>(first));  // saturated: no new layers
  EXPECT_LT(static_cast<double>(removed), 0.02 * static_cast<double>(first));   // noise is not motion
}

}  // namespace
}  // namespace idmp
