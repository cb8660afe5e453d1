#include "aquaev/backend/marginalization.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Eigenvalues>

namespace aquaev::backend {

void Marginalizer::add(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                       std::vector<double*> blocks) {
  entries_.push_back({cost, loss, std::move(blocks)});
}

namespace {
/// Pseudo-inverse-style eigen decomposition helper: returns V, lambda with small ones zeroed.
void eig_clamped(const Eigen::MatrixXd& A, double eps, Eigen::MatrixXd& V, Eigen::VectorXd& l) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  V = es.eigenvectors();
  l = es.eigenvalues();
  const double lmax = l.size() ? std::max(l.maxCoeff(), 0.0) : 0.0;
  for (int i = 0; i < l.size(); ++i) {
    if (!(l(i) > eps * std::max(lmax, 1.0))) l(i) = 0.0;
  }
}
}  // namespace

std::shared_ptr<MarginalPrior> Marginalizer::marginalize(
    const std::set<const double*>& marginalized, double eps) const {
  // Order: marginalised blocks first, then kept ones (in first-seen order for determinism).
  std::vector<double*> order_m, order_k;
  std::map<const double*, int> size_of;
  for (const auto& e : entries_) {
    const auto& sizes = e.cost->parameter_block_sizes();
    for (std::size_t k = 0; k < e.blocks.size(); ++k) {
      if (size_of.emplace(e.blocks[k], sizes[k]).second) {
        (marginalized.count(e.blocks[k]) ? order_m : order_k).push_back(e.blocks[k]);
      }
    }
  }
  if (order_k.empty()) return nullptr;
  std::map<const double*, int> offset;
  int n = 0;
  for (double* b : order_m) {
    offset[b] = n;
    n += tangent_size(size_of[b]);
  }
  const int m_dim = n;
  for (double* b : order_k) {
    offset[b] = n;
    n += tangent_size(size_of[b]);
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);

  for (const auto& e : entries_) {
    const int nr = e.cost->num_residuals();
    const auto& sizes = e.cost->parameter_block_sizes();
    Eigen::VectorXd r(nr);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J;
    std::vector<double*> jptr;
    for (int s : sizes) J.emplace_back(nr, s);
    for (auto& j : J) jptr.push_back(j.data());
    std::vector<const double*> params(e.blocks.begin(), e.blocks.end());
    if (!e.cost->Evaluate(params.data(), r.data(), jptr.data())) continue;
    if (!r.allFinite()) continue;
    double w = 1.0;
    if (e.loss) {
      double rho[3];
      e.loss->Evaluate(r.squaredNorm(), rho);
      w = std::sqrt(std::max(rho[1], 0.0));
    }
    r *= w;
    std::vector<Eigen::MatrixXd> Jt;  // tangent Jacobians (lifted: first columns)
    for (std::size_t k = 0; k < sizes.size(); ++k) {
      Jt.emplace_back(w * J[k].leftCols(tangent_size(sizes[k])));
    }
    for (std::size_t a = 0; a < sizes.size(); ++a) {
      const int oa = offset[e.blocks[a]];
      const int ta = tangent_size(sizes[a]);
      g.segment(oa, ta) += Jt[a].transpose() * r;
      for (std::size_t b = 0; b < sizes.size(); ++b) {
        const int ob = offset[e.blocks[b]];
        const int tb = tangent_size(sizes[b]);
        H.block(oa, ob, ta, tb) += Jt[a].transpose() * Jt[b];
      }
    }
  }

  const int k_dim = n - m_dim;
  Eigen::MatrixXd Hs = H.bottomRightCorner(k_dim, k_dim);
  Eigen::VectorXd gs = g.tail(k_dim);
  if (m_dim > 0) {
    Eigen::MatrixXd V;
    Eigen::VectorXd l;
    eig_clamped(H.topLeftCorner(m_dim, m_dim), eps, V, l);
    Eigen::VectorXd linv = l;
    for (int i = 0; i < l.size(); ++i) linv(i) = l(i) > 0.0 ? 1.0 / l(i) : 0.0;
    const Eigen::MatrixXd Hmm_inv = V * linv.asDiagonal() * V.transpose();
    const Eigen::MatrixXd Hkm = H.bottomLeftCorner(k_dim, m_dim);
    Hs -= Hkm * Hmm_inv * Hkm.transpose();
    gs -= Hkm * Hmm_inv * g.head(m_dim);
  }
  Eigen::MatrixXd V;
  Eigen::VectorXd l;
  eig_clamped(Hs, eps, V, l);
  int rank = 0;
  for (int i = 0; i < l.size(); ++i) rank += l(i) > 0.0 ? 1 : 0;
  if (rank == 0) return nullptr;

  auto prior = std::make_shared<MarginalPrior>();
  prior->J.resize(rank, k_dim);
  prior->r0.resize(rank);
  int row = 0;
  for (int i = 0; i < l.size(); ++i) {
    if (l(i) <= 0.0) continue;
    const double s = std::sqrt(l(i));
    prior->J.row(row) = s * V.col(i).transpose();
    prior->r0(row) = V.col(i).dot(gs) / s;
    ++row;
  }
  for (double* b : order_k) {
    const int s = size_of[b];
    prior->blocks.push_back(b);
    prior->sizes.push_back(s);
    prior->x0.emplace_back(Eigen::Map<const Eigen::VectorXd>(b, s));
  }
  return prior;
}

}  // namespace aquaev::backend
