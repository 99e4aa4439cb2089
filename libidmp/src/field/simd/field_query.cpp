// The field query proper: nearest-first traversal of the snapshot's block BVH with the kernel sums of
// each block inlined, so a block costs one SIMD vector of work and no call or remainder loop.
// Measured and dropped: processing a node's child blocks in place instead of via the stack, leaf
// origins in a separate per-leaf array, prefetching blocks only, and Morton-sorting query batches (for
// this walker alone). Since session 5 queries go through the packet path (field_packet.cpp), whose
// answers do not depend on the batch; this walker stays as the benchmarks' old path (evaluate_legacy).
#include <cmath>
#include <limits>
#include <utility>

#include "field/snapshot_index.hpp"
#include "vec8.hpp"

namespace idmp::detail {
namespace {
constexpr int kL = SnapshotIndex::kLanes;
static_assert(kBvhWidth == 8 && SnapshotIndex::kLanes % 8 == 0, "one v8f per node, whole v8f per block");
constexpr double kInf = std::numeric_limits<double>::infinity();
// Initial bound: finite so that empty child slots (box distance overflowing to inf) never pass.
constexpr float kFar = std::numeric_limits<float>::max();

struct Walker {
  const SnapshotIndex& ix;
  const KernelSetup& k;
  const double* x;
  float bound = kFar;            // squared box distance beyond which a box holds only negligible terms
  float q[3] = {0.f, 0.f, 0.f};  // x in the current block's leaf frame
  // The running sum, kept per lane in double and reduced once at the end: a horizontal sum per
  // block cost more than the block's kernel maths.
  double r0sq = kInf, anchor = kInf;
  float r0f = std::numeric_limits<float>::infinity();  // r0sq in float (it is a float's value)
  v4d acc[5][2] = {};                                  // S, Gx, Gy, Gz, side; lanes 0-3 and 4-7
  const SnapshotIndex::BlockNormals* normals = nullptr;  // set for signed queries only
  float off[3] = {0.f, 0.f, 0.f};
  std::int32_t nearest_leaf = -1;

  void tighten() {
    const double r = k.matern ? std::sqrt(r0sq) + k.prune : 0.0;
    bound = static_cast<float>(k.matern ? r * r : r0sq + k.prune);
  }

  // A new nearest point among the block's r2: move the anchor there and rescale what was summed.
  void move_anchor(v8f r2, v8f dx, v8f dy, v8f dz, std::int32_t lf) {
    const float mn = hmin8(r2);
    int a = 0;
    while (r2[a] != mn) ++a;
    off[0] = dx[a], off[1] = dy[a], off[2] = dz[a];
    const double l = k.l;
    const double new_anchor = k.matern ? std::sqrt(3.0 * double(mn)) / l : double(mn);
    if (r0sq != kInf) {
      const double f =
          k.matern ? std::exp(new_anchor - anchor) : std::exp((new_anchor - anchor) / (2.0 * l * l));
      for (auto& c : acc) c[0] *= f, c[1] *= f;
    }
    r0sq = mn, r0f = mn;
    anchor = new_anchor;
    nearest_leaf = lf;
    tighten();
  }

  // Survivors are expanded after their nearer siblings: fetching them now hides most of the miss.
  void prefetch(std::int32_t id) const {
    const char* p = id >= 0 ? reinterpret_cast<const char*>(&ix.nodes[static_cast<std::size_t>(id)])
                            : reinterpret_cast<const char*>(&ix.blocks[static_cast<std::size_t>(~id)]);
    const std::size_t size = id >= 0 ? sizeof(BvhNode) : sizeof(SnapshotIndex::Block);
    for (std::size_t o = 0; o < size; o += 64) __builtin_prefetch(p + o);
  }

  void block(std::int32_t b) {
    const SnapshotIndex::Block& bk = ix.blocks[static_cast<std::size_t>(b)];
    const std::int32_t lf = bk.leaf;
    for (int a = 0; a < 3; ++a) q[a] = static_cast<float>(x[a] - bk.origin[a]);  // a per-leaf cache cost more
    const SnapshotIndex::BlockNormals* nb = normals ? normals + b : nullptr;
    for (int h = 0; h < kL; h += 8) eight(bk, nb, h, lf);
  }

  // Points [h, h + 8) of a block.
  void eight(const SnapshotIndex::Block& bk, const SnapshotIndex::BlockNormals* nb, int h, std::int32_t lf) {
    const v8f dx = load8(bk.x + h) - q[0], dy = load8(bk.y + h) - q[1], dz = load8(bk.z + h) - q[2];
    const v8f r2 = dx * dx + dy * dy + dz * dz;
    if (mask8(r2 < r0f)) move_anchor(r2, dx, dy, dz, lf);
    const v8f al = load8(bk.alpha + h);
    const float an = static_cast<float>(anchor);
    v8f e, w, ws;
    if (!k.matern) {
      e = exp_nonpos8((an - r2) * k.inv2l2);
      w = al * e;
      ws = w;
    } else {
      v8f u;
      for (int j = 0; j < 8; ++j) u[j] = std::sqrt(r2[j]);
      u *= k.sqrt3_l;
      e = exp_nonpos8(min8(an - u, splat8(0.f)));
      w = al * e;
      ws = w * (1.f + u);
    }
    add8(acc[0], ws), add8(acc[1], w * dx), add8(acc[2], w * dy), add8(acc[3], w * dz);
    // (x - x_j) . n_j = -(dx, dy, dz) . n_j, weighted by the kernel alone (alphas may be negative).
    if (nb) add8(acc[4], e * -(dx * load8(nb->nx + h) + dy * load8(nb->ny + h) + dz * load8(nb->nz + h)));
  }

  void finish(FieldSum* s) const {
    s->r0sq = r0sq, s->anchor = anchor;
    s->S = hsum4(acc[0][0] + acc[0][1]);
    for (int a = 0; a < 3; ++a) s->G[a] = hsum4(acc[a + 1][0] + acc[a + 1][1]), s->nearest_off[a] = off[a];
    s->nearest_leaf = nearest_leaf;
    s->side = hsum4(acc[4][0] + acc[4][1]);
  }

  void run() {
    const float qw[3] = {static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2])};
    // Depth-first, nearest child first; an entry is re-checked when popped as the bound tightens.
    // A path holds at most kBvhWidth - 1 siblings per level, so 512 entries cover any tree that fits in
    // memory.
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
      v8f d2 = splat8(0.f);
      for (int a = 0; a < 3; ++a) {
        const v8f t = max8(max8(load8(n.lo[a]) - qw[a], qw[a] - load8(n.hi[a])), splat8(0.f));
        d2 += t * t;
      }
      // Survivors onto the stack with the nearest on top, so it is expanded next.
      const unsigned m = mask8(d2 <= bound);
      if (m == 0) continue;
      int best = top;
      for (unsigned r = m; r != 0; r &= r - 1) {
        const int c = __builtin_ctz(r);
        prefetch(n.child[c]);
        best = d2[c] < stack_d2[best] || best == top ? top : best;
        stack[top] = n.child[c], stack_d2[top++] = d2[c];
      }
      std::swap(stack[best], stack[top - 1]), std::swap(stack_d2[best], stack_d2[top - 1]);
    }
  }
};

}  // namespace

void accumulate_field(const SnapshotIndex& index, const KernelSetup& k, const double x[3], bool with_side,
                      FieldSum* out) {
  *out = FieldSum{kInf, kInf, 0.0, {0.0, 0.0, 0.0}, 0.0, {0.f, 0.f, 0.f}, -1};
  if (index.empty()) return;
  Walker w{index, k, x};
  if (with_side) w.normals = index.normals.data();
  w.run();
  w.finish(out);
}

}  // namespace idmp::detail
