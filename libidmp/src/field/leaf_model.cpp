#include "field/leaf_model.hpp"

#include <new>

namespace idmp {
namespace {
// The arrays follow the model (the block comes from plain operator new: no alignment padding).
constexpr std::size_t kHeader = (sizeof(LeafModel) + alignof(LeafModel) - 1) / alignof(LeafModel) * alignof(LeafModel);
constexpr int kArrays = 7;  // x, y, z, alpha, nx, ny, nz

struct BlockDeleter {
  void operator()(LeafModel* m) const noexcept {
    m->~LeafModel();
    ::operator delete(static_cast<void*>(m));
  }
};
}  // namespace

LeafModel::LeafModel(std::size_t n, float* t)
    : x(t, n), y(t + n, n), z(t + 2 * n, n), alpha(t + 3 * n, n), nx(t + 4 * n, n), ny(t + 5 * n, n), nz(t + 6 * n, n) {}

std::shared_ptr<LeafModel> LeafModel::create(std::size_t n) {
  const std::size_t bytes = kHeader + kArrays * n * sizeof(float);
  void* p = ::operator new(bytes);
  auto* tail = reinterpret_cast<float*>(static_cast<char*>(p) + kHeader);
  LeafModel* m = new (p) LeafModel(n, tail);
  return std::shared_ptr<LeafModel>(m, BlockDeleter{});
}

}  // namespace idmp
