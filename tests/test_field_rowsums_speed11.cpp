// The SE row sums' fast path (session 11: the remainder after the whole 16-chunks computed 16 wide)
// must give the plain loop's sums bit for bit, for every size of the two sets
// (whole 16-chunks, remainders, fewer than 16 points, none), clustered sets where whole chunks lie
// beyond reach and where none do, and a reach that cuts nothing or everything. Matern and weighted
// sums share the dispatch and are checked too.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "field/pair_sums.hpp"

using namespace idmp::detail;

namespace {
struct Set {
  std::vector<float> x, y, z, w;
};

// n points in clusters of 5-40 (so that runs of 16 fall far from a query point or near it), spread
// over a 0.3 m box around the origin, as a leaf's points and its neighbours' are.
Set clustered(std::mt19937& rng, std::size_t n) {
  std::uniform_real_distribution<float> box(-0.15f, 0.15f), tight(-0.01f, 0.01f), wt(0.1f, 2.f);
  std::uniform_int_distribution<int> run(5, 40);
  Set s;
  while (s.x.size() < n) {
    const float cx = box(rng), cy = box(rng), cz = 0.2f * box(rng);
    for (int k = run(rng); k > 0 && s.x.size() < n; --k) {
      s.x.push_back(cx + tight(rng)), s.y.push_back(cy + tight(rng)), s.z.push_back(cz + tight(rng));
      s.w.push_back(wt(rng));
    }
  }
  return s;
}

std::size_t mismatches(const PairSumArgs& k, const Set& a, const Set& b, bool weighted) {
  const std::size_t na = a.x.size(), nb = b.x.size();
  std::vector<double> fast(na, 0.25), ref(na, 0.25);  // sums add onto what is there
  const float* w = weighted ? b.w.data() : nullptr;
  pair_sums(k, a.x.data(), a.y.data(), a.z.data(), na, b.x.data(), b.y.data(), b.z.data(), w, nb, fast.data());
  pair_sums_reference(k, a.x.data(), a.y.data(), a.z.data(), na, b.x.data(), b.y.data(), b.z.data(), w, nb, ref.data());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < na; ++i) bad += std::memcmp(&fast[i], &ref[i], sizeof(double)) != 0;
  return bad;
}
}  // namespace

TEST(FieldRowsumsSpeed11, FastPathEqualsPlainLoopBitForBit) {
  std::mt19937 rng(17);
  const float l = 0.02f;
  std::size_t checked = 0, nonzero_cut = 0;
  for (float reach : {0.086f, 0.03f, 10.f, 1e-4f}) {
    for (std::size_t nb : {0u, 1u, 7u, 15u, 16u, 17u, 31u, 32u, 33u, 100u, 255u, 256u, 257u, 415u, 700u}) {
      const Set a = clustered(rng, 1 + rng() % 60), b = clustered(rng, nb);
      for (bool matern : {false, true})
        for (bool weighted : {false, true}) {
          const PairSumArgs k{matern, 1.f / l, reach * reach};
          EXPECT_EQ(mismatches(k, a, b, weighted), 0u)
              << "nb " << nb << " reach " << reach << " matern " << matern << " weighted " << weighted;
          ++checked;
        }
      // The sums are not trivially zero: some pairs are within reach.
      std::vector<double> rs(a.x.size(), 0.0);
      pair_sums({false, 1.f / l, reach * reach}, a.x.data(), a.y.data(), a.z.data(), a.x.size(), b.x.data(), b.y.data(),
                b.z.data(), nullptr, nb, rs.data());
      for (double v : rs) nonzero_cut += v > 0.0;
    }
  }
  EXPECT_EQ(checked, 4u * 15u * 4u);
  EXPECT_GT(nonzero_cut, 100u);
}

TEST(FieldRowsumsSpeed11, LeafLikeSetsAgainstThemselves) {
  // A leaf's own points against own + neighbours (the row sums of leaf_rowsums): a is a prefix of b.
  std::mt19937 rng(3);
  for (int rep = 0; rep < 40; ++rep) {
    Set b = clustered(rng, 50 + rng() % 500);
    Set a;
    const std::size_t na = 1 + rng() % 120;
    a.x.assign(b.x.begin(), b.x.begin() + static_cast<std::ptrdiff_t>(std::min(na, b.x.size())));
    a.y.assign(b.y.begin(), b.y.begin() + static_cast<std::ptrdiff_t>(a.x.size()));
    a.z.assign(b.z.begin(), b.z.begin() + static_cast<std::ptrdiff_t>(a.x.size()));
    EXPECT_EQ(mismatches({false, 1.f / 0.02f, 0.0858f * 0.0858f}, a, b, false), 0u) << rep;
  }
}
