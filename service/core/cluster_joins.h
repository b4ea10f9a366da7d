#ifndef POINTCULL_SERVICE_CORE_CLUSTER_JOINS_H_
#define POINTCULL_SERVICE_CORE_CLUSTER_JOINS_H_

// Joining clusters (point index lists): a union-find over their indices, then the joined lists,
// largest first as the segmenter returns them.

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace pointcull::service {

class ClusterJoins {
 public:
  explicit ClusterJoins(std::size_t clusters) : parent_(clusters) { std::iota(parent_.begin(), parent_.end(), 0); }

  std::size_t Root(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  /// False when a and b were joined already.
  bool Join(std::size_t a, std::size_t b) {
    const std::size_t ra = Root(a), rb = Root(b);
    if (ra == rb) return false;
    parent_[ra] = rb;
    ++joins_;
    return true;
  }
  std::size_t joins() const { return joins_; }

  /// Replaces `clusters` by the joined ones, largest first (stable among equals).
  void Apply(std::vector<std::vector<std::uint32_t>>& clusters) {
    if (joins_ == 0) return;
    std::vector<std::vector<std::uint32_t>> merged(clusters.size());
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      auto& into = merged[Root(c)];
      into.insert(into.end(), clusters[c].begin(), clusters[c].end());
    }
    clusters.clear();
    for (auto& m : merged) {
      if (!m.empty()) clusters.push_back(std::move(m));
    }
    std::stable_sort(clusters.begin(), clusters.end(), [](const auto& x, const auto& y) { return x.size() > y.size(); });
  }

 private:
  std::vector<std::size_t> parent_;
  std::size_t joins_ = 0;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_CLUSTER_JOINS_H_
