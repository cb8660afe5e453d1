#include "aquaev/frontend/disparity_prior.hpp"

#include <algorithm>
#include <cstddef>

namespace aquaev::frontend {
namespace {

/// Median of v (lower-middle and upper-middle averaged for even sizes); v is reordered.
float median_of(std::vector<float>& v) {
  const std::size_t n = v.size();
  const std::size_t mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const float upper = v[mid];
  if (n % 2 == 1) return upper;
  const float lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5F * (lower + upper);
}

}  // namespace

std::optional<Eigen::Vector2f> DisparityPrior::prior(std::uint64_t id) const {
  const auto it = by_id_.find(id);
  if (it != by_id_.end()) return it->second;  // Eq. 18, id in D_{k-1}
  return median_;                             // Eq. 18, otherwise: the median prior
}

std::optional<Eigen::Vector2f> DisparityPrior::own(std::uint64_t id) const {
  const auto it = by_id_.find(id);
  if (it == by_id_.end()) return std::nullopt;
  return it->second;
}

void DisparityPrior::update(const std::vector<std::uint64_t>& ids,
                            const std::vector<Eigen::Vector2f>& d) {
  by_id_.clear();
  const std::size_t n = std::min(ids.size(), d.size());
  if (n == 0) return;
  by_id_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) by_id_[ids[i]] = d[i];
  Eigen::Vector2f m;
  for (int c = 0; c < 2; ++c) {
    scratch_.resize(n);
    for (std::size_t i = 0; i < n; ++i) scratch_[i] = d[i][c];
    m[c] = median_of(scratch_);
  }
  median_ = m;
}

void DisparityPrior::reset() {
  by_id_.clear();
  median_.reset();
}

}  // namespace aquaev::frontend
