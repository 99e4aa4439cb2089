#include "field/small_chol.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

// Eight-double GCC vectors (one AVX-512 register, two AVX ones); nothing here crosses a translation unit.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace idmp::detail {
namespace {

using v8d = double __attribute__((vector_size(64)));
constexpr std::size_t kW = 8;  // rows per register chunk
constexpr std::size_t kB = 4;  // columns factored per panel

inline v8d load(const double* p) {
  v8d v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, v8d v) { std::memcpy(p, &v, sizeof v); }

}  // namespace

// Left-looking, four columns at a time: each chunk of eight rows keeps the four target columns in
// registers while it runs over all previous columns (one load and four FMAs per column), so the
// update runs at FMA rather than load/store speed. The row panel of the four columns is packed once
// per panel so the broadcasts read contiguous memory.
bool cholesky_lower_inplace(double* A, std::size_t n) {
  thread_local std::vector<double> panel, spare;  // panel[k * kB + c] = L(j0 + c, k)
  panel.resize(n * kB);
  spare.resize(n);  // the target of the unused columns of a last, narrower panel
  for (std::size_t j0 = 0; j0 < n; j0 += kB) {
    const std::size_t b = std::min(kB, n - j0);
    for (std::size_t k = 0; k < j0; ++k)
      for (std::size_t c = 0; c < kB; ++c) panel[k * kB + c] = c < b ? A[(j0 + c) + k * n] : 0.0;
    // A(i, j0 + c) -= sum_{k < j0} L(i, k) L(j0 + c, k) for i >= j0 (rows above a column's diagonal
    // inside the panel land in the unread upper triangle).
    double* col[kB];
    for (std::size_t c = 0; c < kB; ++c) col[c] = c < b ? A + (j0 + c) * n : spare.data();
    std::size_t i = j0;
    if (j0 > 0) {
      for (; i + kW <= n; i += kW) {
        v8d acc0 = load(col[0] + i), acc1 = load(col[1] + i), acc2 = load(col[2] + i), acc3 = load(col[3] + i);
        for (std::size_t k = 0; k < j0; ++k) {
          const v8d x = load(A + i + k * n);
          const double* p = panel.data() + k * kB;
          acc0 -= p[0] * x, acc1 -= p[1] * x, acc2 -= p[2] * x, acc3 -= p[3] * x;
        }
        store(col[0] + i, acc0), store(col[1] + i, acc1), store(col[2] + i, acc2), store(col[3] + i, acc3);
      }
      for (; i < n; ++i)
        for (std::size_t c = 0; c < b; ++c) {
          double s = col[c][i];
          for (std::size_t k = 0; k < j0; ++k) s -= A[i + k * n] * panel[k * kB + c];
          col[c][i] = s;
        }
    }
    // The panel itself, column by column.
    for (std::size_t c = 0; c < b; ++c) {
      const std::size_t j = j0 + c;
      double* cj = A + j * n;
      const double d2 = cj[j];
      if (!(d2 > 0.0) || !std::isfinite(d2)) return false;
      const double d = std::sqrt(d2), inv = 1.0 / d;
      cj[j] = d;
      for (std::size_t r = j + 1; r < n; ++r) cj[r] *= inv;
      for (std::size_t c2 = c + 1; c2 < b; ++c2) {
        const std::size_t j2 = j0 + c2;
        double* cj2 = A + j2 * n;
        const double l = cj[j2];
        for (std::size_t r = j2; r < n; ++r) cj2[r] -= l * cj[r];
      }
    }
  }
  return true;
}

void cholesky_solve_inplace(const double* L, std::size_t n, double* b) {
  // The reciprocal pivots first (independent divisions pipeline; inside the two sweeps each one
  // would sit on the dependency chain from one column to the next).
  thread_local std::vector<double> inv;
  inv.resize(n);
  for (std::size_t j = 0; j < n; ++j) inv[j] = 1.0 / L[j + j * n];
  // L y = b, column by column (axpy down each column).
  for (std::size_t j = 0; j < n; ++j) {
    const double* c = L + j * n;
    const double y = b[j] * inv[j];
    b[j] = y;
#pragma omp simd
    for (std::size_t r = j + 1; r < n; ++r) b[r] -= y * c[r];
  }
  // L^T x = y, row of L^T = column of L (dot down each column).
  for (std::size_t j = n; j-- > 0;) {
    const double* c = L + j * n;
    double s = 0.0;
#pragma omp simd reduction(+ : s)
    for (std::size_t r = j + 1; r < n; ++r) s += c[r] * b[r];
    b[j] = (b[j] - s) * inv[j];
  }
}

}  // namespace idmp::detail
