// The packet field query (issue 13): up to kPacketSize (16) neighbouring points share one traversal of
// the block BVH, then each point sums its own blocks. Two passes per point instead of the single-point
// session-4 walker's one, because the walker's result depends on the order it meets blocks in
// (its anchor moves and the sum is rescaled; its set of blocks depends on when the bound tightened):
// here the traversal only finds every point's exact nearest point and a superset of its blocks, and
// the sum runs over exactly the blocks within that point's own truncation radius, in block order, with
// the anchor fixed at the nearest point. So a point's answer does not depend on its packet, bit for bit.
#include <algorithm>
#include <cstring>
#include <cstdint>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "field/snapshot_index.hpp"
#include "packet_lanes.hpp"
#include "vec8.hpp"

namespace idmp::detail {
namespace {
constexpr int kL = SnapshotIndex::kLanes;
constexpr int kP = kPacketSize;
static_assert(kL == 8 && kBvhWidth == 8, "one v8f per block and per node");
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kFInf = std::numeric_limits<float>::infinity();
// Finite, so that empty child slots (box distance overflowing to inf) never pass.
constexpr float kFar = std::numeric_limits<float>::max();
// The traversal prunes with bounds this much wider than the final per-point test, so that rounding
// differences between box tests (FMA contraction, node vs block boxes) can never drop a block that
// the final test admits.
constexpr float kSlack = 1.0f + 1.0f / 4096.0f;
// A block the traversal reached, with every packet point's squared distance to its box.
struct Cand {
  vpf d2;
  std::int32_t block;
};

struct Packet {
  const SnapshotIndex& ix;
  const KernelSetup& k;
  const double* x;
  int n;
  std::vector<Cand>& cand;            // blocks reached by the traversal
  std::vector<std::uint64_t>& keys;   // block << kP | the points within their exact bound of its box
  std::vector<std::uint64_t>& sorted;  // keys in block order
  std::vector<std::int32_t>& ids;     // the keys' blocks, padded to whole vectors
  std::vector<std::int32_t>& mine;    // per point: its blocks in order (point i at i * stride)
  std::size_t stride = 0;
  int count[kP] = {};
  float qw[kP][3] = {};
  float plo[3] = {kFInf, kFInf, kFInf}, phi[3] = {-kFInf, -kFInf, -kFInf};  // the packet's box
  float best[kP] = {};                // squared distance to the nearest point so far (exact at the end)
  std::int32_t best_block[kP] = {};   // its block (ties: the lowest block, then the lowest lane)
  float off[kP][3] = {};           // nearest point - x, in its leaf's frame
  float reach[kP] = {};               // per-point traversal bound (slackened)
  float reach_max = kFar;
  // The same per point as vectors (lane i = point i; lanes >= n repeat point 0, masked by `valid`),
  // so one pass tests a block's box against every point of the packet.
  vpf px = splatp(0.f), py = splatp(0.f), pz = splatp(0.f), best_v = splatp(kFInf), reach_v = splatp(kFar);
  unsigned valid = 0;

  // Squared box distance beyond which a box holds only negligible terms for a point whose nearest
  // training point is at squared distance r2.
  float exact_bound(float r2) const {
    if (!(r2 < kFInf)) return kFar;
    const double r = k.matern ? std::sqrt(double(r2)) + k.prune : 0.0;
    const double b = k.matern ? r * r : double(r2) + k.prune;
    return b < double(kFar) ? static_cast<float>(b) : kFar;
  }

  void init() {
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) {
        qw[i][a] = static_cast<float>(x[3 * i + a]);
        plo[a] = std::min(plo[a], qw[i][a]), phi[a] = std::max(phi[a], qw[i][a]);
      }
      best[i] = kFInf, best_block[i] = -1, reach[i] = kFar;
    }
    for (int i = 0; i < kP; ++i) {
      const int j = i < n ? i : 0;
      px[i] = qw[j][0], py[i] = qw[j][1], pz[i] = qw[j][2];
    }
    valid = (1u << n) - 1u;
  }

  // Squared distance from every packet point to a box.
  vpf box_d2(const BvhBox& b) const {
    const vpf tx = maxp(maxp(b.lo[0] - px, px - b.hi[0]), splatp(0.f));
    const vpf ty = maxp(maxp(b.lo[1] - py, py - b.hi[1]), splatp(0.f));
    const vpf tz = maxp(maxp(b.lo[2] - pz, pz - b.hi[2]), splatp(0.f));
    return tx * tx + ty * ty + tz * tz;
  }

  // The block's points relative to x in its leaf frame. One function for both passes.
  static v8f rel(const SnapshotIndex::Block& bk, const double* xi, v8f& dx, v8f& dy, v8f& dz) {
    dx = load8(bk.x) - static_cast<float>(xi[0] - bk.origin[0]);
    dy = load8(bk.y) - static_cast<float>(xi[1] - bk.origin[1]);
    dz = load8(bk.z) - static_cast<float>(xi[2] - bk.origin[2]);
    return dx * dx + dy * dy + dz * dz;
  }

  // d2: every point's squared distance to the block's box (from its parent node's lanes).
  void visit_block(std::int32_t b, vpf d2) {
    if ((le_mask(d2, reach_v) & valid) == 0) return;
    cand.push_back({d2, b});
    // Only points whose nearest point may be here (the slack covers rounding of box vs point distance).
    unsigned near = le_mask(d2, best_v * kSlack) & valid;
    if (near == 0) return;
    const SnapshotIndex::Block& bk = ix.blocks[static_cast<std::size_t>(b)];
    bool moved = false;
    for (; near != 0; near &= near - 1) {
      const int i = __builtin_ctz(near);
      v8f dx, dy, dz;
      const v8f r2 = rel(bk, x + 3 * i, dx, dy, dz);
      const float mn = hmin8(r2);
      if (!(mn < best[i] || (mn == best[i] && b < best_block[i]))) continue;
      const int a = __builtin_ctz(mask8(r2 == mn));  // the lowest lane holding the minimum
      best[i] = mn, best_block[i] = b;
      off[i][0] = dx[a], off[i][1] = dy[a], off[i][2] = dz[a];
      reach[i] = std::min(exact_bound(mn) * kSlack, kFar);
      best_v[i] = mn, reach_v[i] = reach[i];
      moved = true;
    }
    if (moved) reach_max = *std::max_element(reach, reach + n);
  }

  void prefetch(std::int32_t id) const {
    const char* p = id >= 0 ? reinterpret_cast<const char*>(&ix.nodes[static_cast<std::size_t>(id)])
                            : reinterpret_cast<const char*>(&ix.blocks[static_cast<std::size_t>(~id)]);
    const std::size_t size = id >= 0 ? sizeof(BvhNode) : sizeof(SnapshotIndex::Block);
    for (std::size_t o = 0; o < size; o += 64) __builtin_prefetch(p + o);
  }

  // Depth-first over nodes, the nearest child node (to the packet's box) first. A child node is kept if
  // the packet's box is within the widest bound, a block if some point is within its own. A node's block children
  // are visited at once, nearest first, tested per point on the node's own lanes (the same floats as
  // the block's box): no stack round trip and no second fetch of the box.
  void traverse() {
    std::int32_t stack[512];
    float stack_d2[512];
    int top = 0;
    stack[top] = 0, stack_d2[top++] = 0.f;
    while (top > 0) {
      --top;
      if (stack_d2[top] > reach_max) continue;
      const BvhNode& nd = ix.nodes[static_cast<std::size_t>(stack[top])];
      v8f d2 = splat8(0.f);
      for (int a = 0; a < 3; ++a) {
        const v8f t = max8(max8(load8(nd.lo[a]) - phi[a], plo[a] - load8(nd.hi[a])), splat8(0.f));
        d2 += t * t;
      }
      unsigned m = mask8(d2 <= reach_max);
      vpf pd[kBvhWidth];
      int blk[kBvhWidth], nb = 0;
      for (unsigned r = m; r != 0; r &= r - 1) {
        const int c = __builtin_ctz(r);
        // A node child is kept on the packet-box test alone: per-point tests of nodes pruned almost
        // nothing the packet box did not (an extra ~2 nodes per 16 points), and cost a box test per
        // point and child. Blocks are tested per point (their distances go into the candidates).
        if (nd.child[c] >= 0) continue;
        const BvhBox cb{{nd.lo[0][c], nd.lo[1][c], nd.lo[2][c]}, {nd.hi[0][c], nd.hi[1][c], nd.hi[2][c]}};
        pd[c] = box_d2(cb);
        if ((le_mask(pd[c], reach_v) & valid) == 0) {
          m &= ~(1u << c);
        } else {
          m &= ~(1u << c);
          prefetch(nd.child[c]);
          int j = nb++;  // insertion by packet-box distance (ties: child order)
          for (; j > 0 && d2[blk[j - 1]] > d2[c]; --j) blk[j] = blk[j - 1];
          blk[j] = c;
        }
      }
      for (int j = 0; j < nb; ++j)
        if (d2[blk[j]] <= reach_max) visit_block(~nd.child[blk[j]], pd[blk[j]]);
      if (m == 0) continue;
      // Pushed in reverse, so siblings pop in child order.
      int nearest = top;
      for (unsigned r = m; r != 0; r &= ~(1u << (31 - __builtin_clz(r)))) {
        const int c = 31 - __builtin_clz(r);
        if (d2[c] > reach_max) continue;  // the bound may have tightened
        prefetch(nd.child[c]);
        nearest = d2[c] < stack_d2[nearest] || nearest == top ? top : nearest;
        stack[top] = nd.child[c], stack_d2[top++] = d2[c];
      }
      if (top > 0 && nearest < top) std::swap(stack[nearest], stack[top - 1]), std::swap(stack_d2[nearest], stack_d2[top - 1]);
    }
  }

  // After the traversal (bounds final): each point's blocks, those whose box is within its exact
  // bound, in block order. The box distances are the traversal's (the same floats as a fresh test).
  void mark_candidates() {
    vpf bound_v = splatp(-1.f);
    for (int i = 0; i < n; ++i) bound_v[i] = exact_bound(best[i]);
    keys.clear(), ids.clear();
    for (const Cand& c : cand) {
      const unsigned m = le_mask(c.d2, bound_v) & valid;
      if (m != 0) keys.push_back(std::uint64_t(std::uint32_t(c.block)) << kP | m), ids.push_back(c.block);
    }
    order_by_block(keys, ids, sorted);
    stride = keys.size();
    mine.resize(kP * stride);
    for (const std::uint64_t key : sorted)
      for (unsigned m = key & ((1u << kP) - 1u); m != 0; m &= m - 1) {
        const int i = __builtin_ctz(m);
        mine[static_cast<std::size_t>(i) * stride + static_cast<std::size_t>(count[i]++)] = static_cast<std::int32_t>(key >> kP);
      }
  }

  void sum_point(int i, bool with_side, FieldSum* s) {
    if (best_block[i] < 0) return;
    const double r0sq = best[i];
    const double anchor = k.matern ? std::sqrt(3.0 * r0sq) / k.l : r0sq;
    const float an = static_cast<float>(anchor);
    // SE: the exponent (an - r2) / (2 l^2) in base 2 is an_c - r2 c_se (one FMA per lane).
    const float c_se = k.inv2l2 * 1.4426950408889634f, an_c = an * c_se;
    const double* xi = x + 3 * i;
    // Terms are summed per lane in float over runs of kRun blocks, the runs in double: the error of a
    // run is that of its float terms, and the double conversions per block were a fifth of the cost.
    constexpr int kRun = 8;
    v4d acc[5][2] = {};
    v8f part[5] = {};
    v8f pos = {};  // S's positive terms, in float throughout: only their ratio to S is used
    int run = 0;
    auto flush = [&] {
      for (int q = 0; q < 5; ++q) add8(acc[q], part[q]), part[q] = splat8(0.f);
      run = 0;
    };
    // The point's blocks listed first (mark_candidates): the sum loop then has no unpredictable branch
    // and the out-of-order core overlaps the (long, dependent) kernel chains of consecutive blocks.
    const std::int32_t* list = mine.data() + static_cast<std::size_t>(i) * stride;
    for (int c = 0; c < count[i]; ++c) {
      const std::int32_t b = list[c];
      const SnapshotIndex::Block& bk = ix.blocks[static_cast<std::size_t>(b)];
      v8f dx, dy, dz;
      const v8f r2 = rel(bk, xi, dx, dy, dz);
      const v8f al = load8(bk.alpha);
      v8f e, w, ws;
      if (!k.matern) {
        // an <= r2 on every lane (an is the smallest r2 of all blocks, computed the same way).
        e = exp2_kernel8(an_c - r2 * c_se);
        w = al * e;
        ws = w;
      } else {
        v8f u;
        for (int j = 0; j < 8; ++j) u[j] = std::sqrt(r2[j]);
        u *= k.sqrt3_l;
        e = exp_kernel8(min8(an - u, splat8(0.f)));  // (an from double: may exceed u by rounding)
        w = al * e;
        ws = w * (1.f + u);
      }
      part[0] += ws, part[1] += w * dx, part[2] += w * dy, part[3] += w * dz;
      pos += max8(ws, splat8(0.f));
      if (with_side) {
        const SnapshotIndex::BlockNormals& nb = ix.normals[static_cast<std::size_t>(b)];
        part[4] += e * -(dx * load8(nb.nx) + dy * load8(nb.ny) + dz * load8(nb.nz));
      }
      if (++run == kRun) flush();
    }
    flush();
    s->r0sq = r0sq, s->anchor = anchor;
    s->S = hsum4(acc[0][0] + acc[0][1]), s->P = 0.0;
    for (int j = 0; j < 8; ++j) s->P += double(pos[j]);
    for (int a = 0; a < 3; ++a) s->G[a] = hsum4(acc[a + 1][0] + acc[a + 1][1]), s->nearest_off[a] = off[i][a];
    s->side = hsum4(acc[4][0] + acc[4][1]);
    s->nearest_leaf = ix.blocks[static_cast<std::size_t>(best_block[i])].leaf;
  }
};

}  // namespace

void accumulate_packet(const SnapshotIndex& index, const KernelSetup& k, const double* x, int n, bool with_side,
                       FieldSum* out) {
  for (int i = 0; i < n; ++i) out[i] = FieldSum{kInf, kInf, 0.0, 0.0, {0.0, 0.0, 0.0}, 0.0, {0.f, 0.f, 0.f}, -1};
  if (index.empty() || n <= 0) return;
  thread_local std::vector<Cand> cand;  // reused: no allocation per packet
  cand.clear();
  thread_local std::vector<std::uint64_t> keys;
  thread_local std::vector<std::int32_t> mine;
  thread_local std::vector<std::uint64_t> sorted;
  thread_local std::vector<std::int32_t> ids;
  Packet p{index, k, x, std::min(n, kP), cand, keys, sorted, ids, mine};
  p.init();
  p.traverse();
  p.mark_candidates();
  for (int i = 0; i < p.n; ++i) p.sum_point(i, with_side, out + i);
}

}  // namespace idmp::detail
