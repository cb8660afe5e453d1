#pragma once
/// \file The adaptive disparity prior of the paper (Sec. III-D.1, Eqs. 17-19): per-feature
/// disparity from the previous frame if the feature had one, else the component-wise median of the
/// previous frame's accepted disparities.

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace aquaev::frontend {

/// Keeps D_{k-1} (id -> disparity of the previous frame's accepted matches) and its median.
class DisparityPrior {
 public:
  /// Prior d_hat for one feature (Eq. 18): its own previous disparity, else the median, else
  /// nullopt (no match has been accepted yet).
  [[nodiscard]] std::optional<Eigen::Vector2f> prior(std::uint64_t id) const;
  /// The feature's own disparity in D_{k-1}, if it had an accepted match in the previous frame.
  [[nodiscard]] std::optional<Eigen::Vector2f> own(std::uint64_t id) const;

  /// Replaces D_{k-1} by this frame's accepted disparities d = p_l - p_r (Eq. 17) and recomputes
  /// the median. A frame with no accepted match keeps the previous median (per-id entries are
  /// cleared), so one bad frame does not throw the prior away.
  void update(const std::vector<std::uint64_t>& ids, const std::vector<Eigen::Vector2f>& d);

  /// Median of the last non-empty frame's disparities (component-wise).
  [[nodiscard]] const std::optional<Eigen::Vector2f>& median() const { return median_; }
  [[nodiscard]] std::size_t size() const { return by_id_.size(); }
  void reset();

 private:
  std::unordered_map<std::uint64_t, Eigen::Vector2f> by_id_;
  std::optional<Eigen::Vector2f> median_;
  std::vector<float> scratch_;
};

}  // namespace aquaev::frontend
