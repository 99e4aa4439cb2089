#include "field/leaf_model.hpp"

#include <new>

namespace idmp {
namespace {
// The arrays follow the model (the block comes from plain operator new: no alignment padding).
constexpr std::size_t kHeader = (sizeof(LeafModel) + alignof(LeafModel) - 1) / alignof(LeafModel) * alignof(LeafModel);
constexpr int kArrays = 7;  // x, y, z, alpha, nx, ny, nz, then the block order (16 or 32 bits per point)
constexpr std::size_t kNarrowOrder = 65536;
std::size_t order_bytes(std::size_t n) { return n * (n <= kNarrowOrder ? sizeof(std::uint16_t) : sizeof(std::uint32_t)); }

struct BlockDeleter {
  void operator()(LeafModel* m) const noexcept {
    m->~LeafModel();
    ::operator delete(static_cast<void*>(m));
  }
};
}  // namespace

LeafModel::LeafModel(std::size_t n, float* t)
    : x(t, n), y(t + n, n), z(t + 2 * n, n), alpha(t + 3 * n, n), nx(t + 4 * n, n), ny(t + 5 * n, n), nz(t + 6 * n, n) {
  // The order follows the floats (4-byte aligned, so either width is aligned).
  void* order = t + kArrays * n;
  if (n <= kNarrowOrder) block_order = {static_cast<std::uint16_t*>(order), n};
  else block_order_wide = {static_cast<std::uint32_t*>(order), n};
}

std::shared_ptr<LeafModel> LeafModel::create(std::size_t n) {
  const std::size_t bytes = kHeader + kArrays * n * sizeof(float) + order_bytes(n);
  void* p = ::operator new(bytes);
  auto* tail = reinterpret_cast<float*>(static_cast<char*>(p) + kHeader);
  LeafModel* m = new (p) LeafModel(n, tail);
  return std::shared_ptr<LeafModel>(m, BlockDeleter{});
}

}  // namespace idmp
