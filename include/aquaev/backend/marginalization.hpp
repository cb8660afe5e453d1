#pragma once
/// \file Marginalisation by Schur complement: factors touching the blocks to remove are
/// linearised at the current estimate and folded into a MarginalPrior on the remaining blocks.

#include <memory>
#include <set>
#include <vector>

#include <ceres/ceres.h>

#include "aquaev/backend/factors.hpp"

namespace aquaev::backend {

/// Collects factors and marginalises a set of parameter blocks out of them.
class Marginalizer {
 public:
  /// Adds a factor (not owned; must live until marginalize() returns) on `blocks`; `loss` may be
  /// null. Block sizes are taken from the cost function.
  void add(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
           std::vector<double*> blocks);

  /// Removes the blocks in `marginalized` by Schur complement and returns the prior on every
  /// other block the factors touched; null when nothing remains. Eigenvalues below
  /// `eps` (relative to the largest) are treated as zero.
  std::shared_ptr<MarginalPrior> marginalize(const std::set<const double*>& marginalized,
                                             double eps = 1e-10) const;

 private:
  struct Entry {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::vector<double*> blocks;
  };
  std::vector<Entry> entries_;
};

}  // namespace aquaev::backend
