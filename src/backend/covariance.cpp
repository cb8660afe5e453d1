/// Marginal covariance from J^T J of a solved problem (docs/backend.md, "Covariance").

#include "aquaev/backend/covariance.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/Cholesky>

namespace aquaev::backend {

namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Where a parameter block's columns go.
struct Column {
  enum Kind { kConstant, kDense, kScalar } kind = kConstant;
  int index = 0;        ///< dense: offset in the dense part; scalar: index of the eliminated block
  int size = 0;         ///< tangent size
  int ambient = 0;      ///< ambient size
  int block = -1;       ///< dense: index of the block in the dense order
  int plus_jac = -1;    ///< offset of the manifold's PlusJacobian (ambient x size) in the store
  bool lifted = false;  ///< the PlusJacobian is [I; 0]: the tangent Jacobian is the first columns
};

/// Ceres' robust-loss correction of a residual block's Jacobian (ceres/internal/corrector.cc):
/// J <- sqrt(rho') (I - alpha r r^T / |r|^2) J with alpha = 1 - sqrt(1 + 2 |r|^2 rho'' / rho')
/// when rho'' > 0, else alpha = 0.
struct Corrector {
  double sqrt_rho1 = 1.0, alpha_sq_norm = 0.0;
  Corrector(double sq_norm, const double rho[3]) : sqrt_rho1(std::sqrt(rho[1])) {
    if (sq_norm == 0.0 || rho[2] <= 0.0) return;
    const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * sq_norm * rho[2] / rho[1]);
    alpha_sq_norm = alpha / sq_norm;
  }
  void apply(const Eigen::Map<const Eigen::VectorXd>& r, Eigen::Map<RowMajor>& J) const {
    if (alpha_sq_norm == 0.0) {
      J *= sqrt_rho1;
      return;
    }
    const Eigen::RowVectorXd rtJ = r.transpose() * J;
    J = sqrt_rho1 * (J - alpha_sq_norm * r * rtJ);
  }
};

}  // namespace

std::optional<Eigen::MatrixXd> marginal_covariance(ceres::Problem& problem,
                                                   const std::vector<double*>& targets) {
  for (double* t : targets) {
    if (!problem.HasParameterBlock(t) || problem.IsParameterBlockConstant(t)) return std::nullopt;
  }
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  std::unordered_map<const double*, Column> cols;
  cols.reserve(blocks.size());
  std::vector<double> plus_jac;  // the manifolds' PlusJacobians at the current values
  for (double* b : blocks) {
    Column c;
    c.size = problem.ParameterBlockTangentSize(b);
    c.ambient = problem.ParameterBlockSize(b);
    if (!problem.IsParameterBlockConstant(b))
      c.kind = c.size == 1 ? Column::kScalar : Column::kDense;
    const ceres::Manifold* manifold = problem.GetManifold(b);
    if (manifold && c.kind != Column::kConstant) {
      c.plus_jac = static_cast<int>(plus_jac.size());
      plus_jac.resize(plus_jac.size() + static_cast<std::size_t>(c.ambient * c.size));
      if (!manifold->PlusJacobian(b, plus_jac.data() + c.plus_jac)) return std::nullopt;
      const Eigen::Map<const RowMajor> P(plus_jac.data() + c.plus_jac, c.ambient, c.size);
      c.lifted = P.topRows(c.size).isIdentity(0.0) && P.bottomRows(c.ambient - c.size).isZero(0.0);
    }
    cols.emplace(b, c);
  }
  for (double* t : targets) cols[t].kind = Column::kDense;

  // The residuals' blocks, flattened; a scalar block that shares a residual with another scalar
  // block cannot be eliminated on its own: it joins the dense part.
  std::vector<ceres::ResidualBlockId> residuals;
  problem.GetResidualBlocks(&residuals);
  std::vector<double*> flat, tmp;
  std::vector<Column*> flat_cols;
  std::vector<std::size_t> begin;
  begin.reserve(residuals.size() + 1);
  flat.reserve(3 * residuals.size());
  flat_cols.reserve(3 * residuals.size());
  for (const ceres::ResidualBlockId id : residuals) {
    const std::size_t first = flat.size();
    begin.push_back(first);
    problem.GetParameterBlocksForResidualBlock(id, &tmp);
    int scalars = 0;
    for (double* b : tmp) {
      Column* c = &cols[b];  // references to map elements stay valid
      flat.push_back(b);
      flat_cols.push_back(c);
      scalars += c->kind == Column::kScalar ? 1 : 0;
    }
    if (scalars > 1) {
      for (std::size_t j = first; j < flat.size(); ++j) {
        if (flat_cols[j]->kind == Column::kScalar) flat_cols[j]->kind = Column::kDense;
      }
    }
  }
  begin.push_back(flat.size());

  // Dense order: the other dense blocks (in the problem's order), then the targets.
  int n_dense = 0, n_blocks = 0, n_scalar = 0;
  std::vector<int> block_offset, block_size;
  const auto add_dense = [&](Column& c) {
    c.index = n_dense;
    c.block = n_blocks++;
    block_offset.push_back(n_dense);
    block_size.push_back(c.size);
    n_dense += c.size;
  };
  for (double* b : blocks) {
    Column& c = cols[b];
    if (c.kind == Column::kScalar) c.index = n_scalar++;
    const bool is_target = std::find(targets.begin(), targets.end(), b) != targets.end();
    if (c.kind == Column::kDense && !is_target) add_dense(c);
  }
  const int n_others = n_dense;
  for (double* t : targets) add_dense(cols[t]);

  // Information: the dense part H (upper block triangle), and per eliminated block its diagonal
  // d and its coupling column to the dense part (with the dense blocks it touches).
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n_dense, n_dense);
  Eigen::MatrixXd H_ds = Eigen::MatrixXd::Zero(n_dense, n_scalar);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n_scalar);
  std::vector<std::vector<int>> touched(static_cast<std::size_t>(n_scalar));
  std::vector<double> res_buf, amb_buf, jac_buf;
  std::vector<double*> amb_ptr, jac_ptr;
  std::vector<const Column*> rb_cols;
  for (std::size_t r = 0; r < residuals.size(); ++r) {
    // The cost function's Jacobians (ambient) times the PlusJacobians, then the robust loss's
    // correction: what Ceres' ResidualBlock::Evaluate gives its solver.
    const ceres::CostFunction* cost = problem.GetCostFunctionForResidualBlock(residuals[r]);
    const int m = cost->num_residuals();
    const std::size_t nb = begin[r + 1] - begin[r];
    rb_cols.assign(nb, nullptr);
    std::size_t need = 0, need_amb = 0;
    for (std::size_t j = 0; j < nb; ++j) {
      const Column& c = *flat_cols[begin[r] + j];
      rb_cols[j] = &c;
      if (c.kind == Column::kConstant) continue;
      need += static_cast<std::size_t>(m * c.size);
      need_amb += static_cast<std::size_t>(m * c.ambient);
    }
    if (need == 0) continue;
    res_buf.resize(static_cast<std::size_t>(m));
    jac_buf.resize(need);
    amb_buf.resize(need_amb);
    jac_ptr.assign(nb, nullptr);
    amb_ptr.assign(nb, nullptr);
    std::size_t at = 0, at_amb = 0;
    for (std::size_t j = 0; j < nb; ++j) {
      if (rb_cols[j]->kind == Column::kConstant) continue;
      jac_ptr[j] = jac_buf.data() + at;
      amb_ptr[j] = amb_buf.data() + at_amb;
      at += static_cast<std::size_t>(m * rb_cols[j]->size);
      at_amb += static_cast<std::size_t>(m * rb_cols[j]->ambient);
    }
    if (!cost->Evaluate(flat.data() + begin[r], res_buf.data(), amb_ptr.data())) {
      return std::nullopt;
    }
    const Eigen::Map<const Eigen::VectorXd> res(res_buf.data(), m);
    const ceres::LossFunction* loss = problem.GetLossFunctionForResidualBlock(residuals[r]);
    double rho[3] = {0.0, 1.0, 0.0};
    if (loss) loss->Evaluate(res.squaredNorm(), rho);
    const Corrector corrector(res.squaredNorm(), rho);
    for (std::size_t j = 0; j < nb; ++j) {
      const Column& c = *rb_cols[j];
      if (c.kind == Column::kConstant) continue;
      const Eigen::Map<const RowMajor> A(amb_ptr[j], m, c.ambient);
      Eigen::Map<RowMajor> J(jac_ptr[j], m, c.size);
      if (c.lifted) {
        J = A.leftCols(c.size);
      } else if (c.plus_jac >= 0) {
        J.noalias() =
            A * Eigen::Map<const RowMajor>(plus_jac.data() + c.plus_jac, c.ambient, c.size);
      } else {
        J = A;
      }
      if (loss) corrector.apply(res, J);
    }
    int scalar = -1;
    const double* j_scalar = nullptr;
    for (std::size_t j = 0; j < nb; ++j) {
      if (rb_cols[j]->kind == Column::kScalar) {
        scalar = rb_cols[j]->index;
        j_scalar = jac_ptr[j];
      }
    }
    const Eigen::Map<const Eigen::VectorXd> Js(j_scalar, j_scalar ? m : 0);
    if (scalar >= 0) d(scalar) += Js.squaredNorm();
    for (std::size_t a = 0; a < nb; ++a) {
      const Column& ca = *rb_cols[a];
      if (ca.kind != Column::kDense) continue;
      const Eigen::Map<const RowMajor> Ja(jac_ptr[a], m, ca.size);
      for (std::size_t b = 0; b < nb; ++b) {
        const Column& cb = *rb_cols[b];
        if (cb.kind != Column::kDense || cb.block < ca.block) continue;
        const Eigen::Map<const RowMajor> Jb(jac_ptr[b], m, cb.size);
        H.block(ca.index, cb.index, ca.size, cb.size).noalias() += Ja.transpose() * Jb;
      }
      if (scalar >= 0) {
        H_ds.col(scalar).segment(ca.index, ca.size).noalias() += Ja.transpose() * Js;
        auto& t = touched[static_cast<std::size_t>(scalar)];
        if (std::find(t.begin(), t.end(), ca.block) == t.end()) t.push_back(ca.block);
      }
    }
  }

  // Schur complement onto the dense part: H -= h h^T / d per eliminated block, on the blocks it
  // touches only.
  for (int l = 0; l < n_scalar; ++l) {
    if (!(d(l) > 0.0)) continue;  // no information: its coupling is zero too
    auto& t = touched[static_cast<std::size_t>(l)];
    std::sort(t.begin(), t.end());
    const double inv = 1.0 / d(l);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const int oa = block_offset[static_cast<std::size_t>(t[i])];
      const int sa = block_size[static_cast<std::size_t>(t[i])];
      for (std::size_t k = i; k < t.size(); ++k) {
        const int ob = block_offset[static_cast<std::size_t>(t[k])];
        const int sb = block_size[static_cast<std::size_t>(t[k])];
        H.block(oa, ob, sa, sb).noalias() -=
            (inv * H_ds.col(l).segment(oa, sa)) * H_ds.col(l).segment(ob, sb).transpose();
      }
    }
  }

  // H = U^T U; the targets come last, so their marginal information is U_tt^T U_tt.
  const Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt(H);
  if (llt.info() != Eigen::Success) return std::nullopt;
  const int nt = n_dense - n_others;
  const Eigen::MatrixXd U_tt = llt.matrixU().toDenseMatrix().bottomRightCorner(nt, nt);
  const Eigen::MatrixXd U_inv =
      U_tt.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(nt, nt));
  Eigen::MatrixXd cov = U_inv * U_inv.transpose();
  if (!cov.allFinite()) return std::nullopt;
  return cov;
}

}  // namespace aquaev::backend
