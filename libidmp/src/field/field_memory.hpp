#pragma once
// Memory one map shares between its snapshots (and, through the mapper, with its per-frame Frustum
// Fields): the byte budget of the cached variance factors and the recycled snapshot-index storage.
// Owned through shared_ptr by the DistanceField, and by every leaf GP and snapshot index that draws
// from it, so a snapshot may outlive its field. Nothing here is process-wide: two maps never share a
// budget or a recycler unless their owner hands one to both.
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "field/local_gp.hpp"
#include "field/snapshot_index.hpp"

namespace idmp::detail {

/// Indexes whose snapshots are gone, kept with their arrays' capacity for the next build. An update
/// builds one or two (the map's and the mapper's Frustum Field's) while the previous map index is still
/// published; taking their memory back instead of freeing it keeps ~5 MB per update at 2 cm out of the
/// heap's churn (blocks freed and reallocated a little larger each frame leave holes, RESULTS §34).
/// Thread safety: take and give lock one mutex (snapshots die on any thread). It keeps at most kKeep
/// indexes, freed with the recycler (i.e. with the last snapshot or field that holds it).
class IndexRecycler {
 public:
  static constexpr std::size_t kKeep = 3;
  IndexRecycler() { free_.reserve(kKeep); }  // give() must not allocate (it runs in a deleter)
  /// The kept index that fits n blocks most tightly, else the largest (it grows), else a new one.
  std::unique_ptr<SnapshotIndex> take(std::size_t n) {
    std::lock_guard<std::mutex> lock(mu_);
    std::size_t best = free_.size();
    for (std::size_t i = 0; i < free_.size(); ++i) {
      const std::size_t c = free_[i]->blocks.capacity();
      if (best == free_.size()) {
        best = i;
        continue;
      }
      const std::size_t cb = free_[best]->blocks.capacity();
      const bool fits = c >= n, best_fits = cb >= n;
      if ((fits && (!best_fits || c < cb)) || (!fits && !best_fits && c > cb)) best = i;
    }
    if (best == free_.size()) return std::make_unique<SnapshotIndex>();
    std::unique_ptr<SnapshotIndex> ix = std::move(free_[best]);
    free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(best));
    return ix;
  }
  void give(SnapshotIndex* ix) noexcept {
    std::unique_ptr<SnapshotIndex> owned(ix);
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.size() < kKeep) free_.push_back(std::move(owned));  // else freed here
  }

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<SnapshotIndex>> free_;
};

struct FieldMemory {
  std::shared_ptr<FactorBudget> factors = std::make_shared<FactorBudget>();
  std::shared_ptr<IndexRecycler> indexes = std::make_shared<IndexRecycler>();
};

}  // namespace idmp::detail
