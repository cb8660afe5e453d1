#pragma once
/// \file Marginal covariance of a few parameter blocks of a solved ceres::Problem, from the
/// Gauss-Newton information J^T J at the current values (docs/backend.md, "Covariance").

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <ceres/ceres.h>

namespace aquaev::backend {

/// Covariance, in the tangent spaces of `targets` (concatenated in that order), of those blocks
/// with every other non-constant block of `problem` marginalised: the inverse of the Schur
/// complement of J^T J onto the targets. Constant blocks are held (the result is conditioned on
/// them). J is what Ceres' solver uses: manifolds and the robust losses' corrections applied
/// (Problem::EvaluateResidualBlock with apply_loss_function). Blocks of tangent size 1 that share
/// no residual with another such block (inverse depths) are eliminated first by their diagonal
/// information; the rest is dense. Bounds are ignored. Returns nullopt when a target is missing
/// or constant, or when the information is not positive definite (a gauge freedom left open).
std::optional<Eigen::MatrixXd> marginal_covariance(ceres::Problem& problem,
                                                   const std::vector<double*>& targets);

}  // namespace aquaev::backend
