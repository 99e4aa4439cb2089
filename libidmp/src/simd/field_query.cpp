// The field query proper: nearest-first traversal of the snapshot's block BVH with the kernel sums of
// each block inlined, so a block costs one SIMD vector of work and no call or remainder loop.
#include <cmath>
#include <limits>

#include "fast_exp.hpp"
#include "snapshot_index.hpp"

namespace idmp::detail {
namespace {
constexpr int kL = SnapshotIndex::kLanes;
constexpr int kW = kBvhWidth;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Initial bound: finite so that empty child slots (box distance overflowing to inf) never pass.
constexpr float kFar = std::numeric_limits<float>::max();

struct Walker {
  const SnapshotIndex& ix;
  const KernelSetup& k;
  const double* x;
  FieldSum* s;
  float bound = kFar;  // squared box distance beyond which a box holds only negligible terms
  std::int32_t cur_leaf = -1;
  float q[3] = {0.f, 0.f, 0.f};  // x in cur_leaf's frame

  void tighten() {
    const double r = k.matern ? std::sqrt(s->r0sq) + k.prune : 0.0;
    bound = static_cast<float>(k.matern ? r * r : s->r0sq + k.prune);
  }

  void block(std::int32_t b) {
    const std::int32_t lf = ix.leaf[static_cast<std::size_t>(b)];
    if (lf != cur_leaf) {
      cur_leaf = lf;
      for (int a = 0; a < 3; ++a)
        q[a] = static_cast<float>(x[a] - ix.origin[3 * static_cast<std::size_t>(lf) + a]);
    }
    const std::size_t o = static_cast<std::size_t>(b) * kL;
    const float *px = ix.x.data() + o, *py = ix.y.data() + o, *pz = ix.z.data() + o,
                *al = ix.alpha.data() + o;
    alignas(32) float r2[kL];
    float mn = std::numeric_limits<float>::infinity();
#pragma omp simd reduction(min : mn)
    for (int j = 0; j < kL; ++j) {
      const float dx = px[j] - q[0], dy = py[j] - q[1], dz = pz[j] - q[2];
      r2[j] = dx * dx + dy * dy + dz * dz;
      mn = r2[j] < mn ? r2[j] : mn;
    }
    if (mn < s->r0sq) {  // a new nearest point: move the anchor there and rescale what was summed
      int a = 0;
      while (r2[a] != mn) ++a;
      s->nearest_off[0] = px[a] - q[0], s->nearest_off[1] = py[a] - q[1], s->nearest_off[2] = pz[a] - q[2];
      const double l = k.l;
      const double new_anchor = k.matern ? std::sqrt(3.0 * double(mn)) / l : double(mn);
      if (s->r0sq != kInf) {
        const double f =
            k.matern ? std::exp(new_anchor - s->anchor) : std::exp((new_anchor - s->anchor) / (2.0 * l * l));
        s->S *= f;
        s->G[0] *= f, s->G[1] *= f, s->G[2] *= f;
      }
      s->r0sq = mn;
      s->anchor = new_anchor;
      s->nearest_leaf = lf;
      tighten();
    }
    float sum = 0.f, gx = 0.f, gy = 0.f, gz = 0.f;
    if (!k.matern) {
      const float an = static_cast<float>(s->anchor);
#pragma omp simd reduction(+ : sum, gx, gy, gz)
      for (int j = 0; j < kL; ++j) {
        const float w = al[j] * exp_nonpos<float>((an - r2[j]) * k.inv2l2);
        sum += w;
        gx += w * (px[j] - q[0]);
        gy += w * (py[j] - q[1]);
        gz += w * (pz[j] - q[2]);
      }
    } else {
      const float ua = static_cast<float>(s->anchor);
#pragma omp simd reduction(+ : sum, gx, gy, gz)
      for (int j = 0; j < kL; ++j) {
        const float u = std::sqrt(r2[j]) * k.sqrt3_l;
        const float e = ua - u;
        const float w = al[j] * exp_nonpos<float>(e < 0.f ? e : 0.f);
        sum += w * (1.f + u);
        gx += w * (px[j] - q[0]);
        gy += w * (py[j] - q[1]);
        gz += w * (pz[j] - q[2]);
      }
    }
    s->S += sum;
    s->G[0] += gx, s->G[1] += gy, s->G[2] += gz;
  }

  void run() {
    const float qw[3] = {static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2])};
    // Depth-first, nearest child first; an entry is re-checked when popped as the bound tightens.
    // A path holds at most kW - 1 siblings per level, so 512 entries cover any tree that fits in memory.
    std::int32_t stack[512];
    float stack_d2[512];
    int top = 0;
    stack[top] = 0, stack_d2[top++] = 0.f;
    while (top > 0) {
      --top;
      if (stack_d2[top] > bound) continue;
      const std::int32_t id = stack[top];
      if (id < 0) {
        block(~id);
        continue;
      }
      const BvhNode& n = ix.nodes[static_cast<std::size_t>(id)];
      alignas(32) float d2[kW];
#pragma omp simd
      for (int c = 0; c < kW; ++c) {
        float t2 = 0.f;
        for (int a = 0; a < 3; ++a) {
          const float lo = n.lo[a][c] - qw[a], hi = qw[a] - n.hi[a][c];
          const float t = lo > hi ? lo : hi;
          t2 += t > 0.f ? t * t : 0.f;
        }
        d2[c] = t2;
      }
      // Survivors sorted by decreasing distance onto the stack, so the nearest is expanded next.
      const int base = top;
      for (int c = 0; c < kW; ++c) {
        if (!(d2[c] <= bound)) continue;
        int p = top++;
        while (p > base && stack_d2[p - 1] < d2[c])
          stack[p] = stack[p - 1], stack_d2[p] = stack_d2[p - 1], --p;
        stack[p] = n.child[c], stack_d2[p] = d2[c];
      }
    }
  }
};

}  // namespace

void accumulate_field(const SnapshotIndex& index, const KernelSetup& k, const double x[3], FieldSum* out) {
  *out = FieldSum{kInf, kInf, 0.0, {0.0, 0.0, 0.0}, {0.f, 0.f, 0.f}, -1};
  if (index.empty()) return;
  Walker w{index, k, x, out};
  w.run();
}

}  // namespace idmp::detail
