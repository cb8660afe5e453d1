#include "aquaev/backend/factors.hpp"

#include <Eigen/Cholesky>

#include "aquaev/backend/so3.hpp"

namespace aquaev::backend {

namespace {
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
template <int R, int C>
using RowMap = Eigen::Map<Eigen::Matrix<double, R, C, Eigen::RowMajor>>;

struct PoseView {
  Eigen::Map<const Vec3> p;
  Eigen::Map<const Eigen::Quaterniond> q;
  explicit PoseView(const double* x) : p(x), q(x + 3) {}
};

/// d(x/z, y/z)/d(p).
Eigen::Matrix<double, 2, 3> projection_jacobian(const Vec3& p) {
  const double iz = 1.0 / p.z();
  Eigen::Matrix<double, 2, 3> J;
  J << iz, 0.0, -p.x() * iz * iz, 0.0, iz, -p.y() * iz * iz;
  return J;
}
}  // namespace

// ---- PoseManifold
// --------------------------------------------------------------------------------
bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const PoseView X(x);
  Eigen::Map<Vec3> p(x_plus_delta);
  Eigen::Map<Eigen::Quaterniond> q(x_plus_delta + 3);
  p = X.p + Eigen::Map<const Vec3>(delta);
  q = (X.q * so3::exp_quat(Eigen::Map<const Vec3>(delta + 3))).normalized();
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  RowMap<7, 6> J(jacobian);
  J.setZero();
  J.topRows<6>().setIdentity();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const PoseView X(x), Y(y);
  Eigen::Map<Vec3>{y_minus_x} = Y.p - X.p;
  Eigen::Map<Vec3>{y_minus_x + 3} = so3::log(X.q.conjugate() * Y.q);
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  RowMap<6, 7> J(jacobian);
  J.setZero();
  J.leftCols<6>().setIdentity();
  return true;
}

// ---- ReprojectionFactor
// --------------------------------------------------------------------------
ReprojectionFactor::ReprojectionFactor(const Eigen::Vector2d& bearing_anchor,
                                       const Eigen::Vector2d& xn_obs,
                                       const Eigen::Isometry3d& T_b_ca,
                                       const Eigen::Isometry3d& T_b_ct, double sqrt_info)
    : bearing_(bearing_anchor.x(), bearing_anchor.y(), 1.0),
      obs_(xn_obs),
      R_b_ca_(T_b_ca.linear()),
      R_b_ct_(T_b_ct.linear()),
      t_b_ca_(T_b_ca.translation()),
      t_b_ct_(T_b_ct.translation()),
      sqrt_info_(sqrt_info) {}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const PoseView Pi(parameters[0]), Pj(parameters[1]);
  const double rho = parameters[2][0];
  const Mat3 Ri = Pi.q.toRotationMatrix();
  const Mat3 Rj = Pj.q.toRotationMatrix();
  const Vec3 p_ca = bearing_ / rho;
  const Vec3 p_bi = R_b_ca_ * p_ca + t_b_ca_;
  const Vec3 p_w = Ri * p_bi + Pi.p;
  const Vec3 p_bj = Rj.transpose() * (p_w - Pj.p);
  const Vec3 p_ct = R_b_ct_.transpose() * (p_bj - t_b_ct_);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (p_ct.head<2>() / p_ct.z() - obs_);
  if (!jacobians) return true;
  const Eigen::Matrix<double, 2, 3> Jproj = sqrt_info_ * projection_jacobian(p_ct);
  const Eigen::Matrix<double, 2, 3> J_bj = Jproj * R_b_ct_.transpose();  // d r / d p_bj
  const Eigen::Matrix<double, 2, 3> J_w = J_bj * Rj.transpose();         // d r / d p_w
  if (jacobians[0]) {
    RowMap<2, 7> J(jacobians[0]);
    J.setZero();
    J.block<2, 3>(0, 0) = J_w;
    J.block<2, 3>(0, 3) = -J_w * Ri * so3::skew(p_bi);
  }
  if (jacobians[1]) {
    RowMap<2, 7> J(jacobians[1]);
    J.setZero();
    J.block<2, 3>(0, 0) = -J_w;
    J.block<2, 3>(0, 3) = J_bj * so3::skew(p_bj);
  }
  if (jacobians[2]) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[2]);
    J = J_w * Ri * R_b_ca_ * (-bearing_ / (rho * rho));
  }
  return true;
}

// ---- StereoAnchorFactor
// --------------------------------------------------------------------------
StereoAnchorFactor::StereoAnchorFactor(const Eigen::Vector2d& bearing_anchor,
                                       const Eigen::Vector2d& xn_right,
                                       const Eigen::Isometry3d& T_cr_cl, double sqrt_info)
    : bearing_(bearing_anchor.x(), bearing_anchor.y(), 1.0),
      obs_(xn_right),
      R_(T_cr_cl.linear()),
      t_(T_cr_cl.translation()),
      sqrt_info_(sqrt_info) {}

bool StereoAnchorFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const double rho = parameters[0][0];
  const Vec3 p_cr = R_ * bearing_ / rho + t_;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (p_cr.head<2>() / p_cr.z() - obs_);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[0]);
    J = sqrt_info_ * projection_jacobian(p_cr) * R_ * (-bearing_ / (rho * rho));
  }
  return true;
}

// ---- ImuFactor
// -----------------------------------------------------------------------------------
ImuFactor::ImuFactor(const Preintegration* pre, const Eigen::Vector3d& g_w) : pre_(pre), g_(g_w) {
  Eigen::Matrix<double, 15, 15> cov = pre->covariance();
  cov.diagonal().array() += 1e-15;  // keeps a zero random walk invertible
  Eigen::Matrix<double, 15, 15> info = cov.inverse();
  info = 0.5 * (info + info.transpose()).eval();
  sqrt_info_ = Eigen::LLT<Eigen::Matrix<double, 15, 15>>(info).matrixL().transpose();
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals,
                         double** jacobians) const {
  const PoseView Pi(parameters[0]), Pj(parameters[2]);
  const Eigen::Map<const Vec3> vi(parameters[1]), bai(parameters[1] + 3), bgi(parameters[1] + 6);
  const Eigen::Map<const Vec3> vj(parameters[3]), baj(parameters[3] + 3), bgj(parameters[3] + 6);
  const double dt = pre_->dt();
  const Mat3 Ri = Pi.q.toRotationMatrix();
  const Mat3 Rj = Pj.q.toRotationMatrix();
  const Mat3 RiT = Ri.transpose();
  const Vec3 dbg = bgi - pre_->bg_lin();
  const Mat3 dR = pre_->corrected_dR(bgi);
  const Vec3 dv = pre_->corrected_dv(bai, bgi);
  const Vec3 dp = pre_->corrected_dp(bai, bgi);

  const Vec3 u_p = RiT * (Pj.p - Pi.p - vi * dt - 0.5 * g_ * dt * dt);
  const Vec3 u_v = RiT * (vj - vi - g_ * dt);
  const Mat3 E = dR.transpose() * RiT * Rj;
  Eigen::Matrix<double, 15, 1> r;
  r.segment<3>(kP) = u_p - dp;
  r.segment<3>(kR) = so3::log(E);
  r.segment<3>(kV) = u_v - dv;
  r.segment<3>(kBa) = baj - bai;
  r.segment<3>(kBg) = bgj - bgi;
  Eigen::Map<Eigen::Matrix<double, 15, 1>>{residuals} = sqrt_info_ * r;
  if (!jacobians) return true;

  const Vec3 rR = r.segment<3>(kR);
  const Mat3 JrInv = so3::right_jacobian_inv(rR);
  const Mat3 I = Mat3::Identity();
  if (jacobians[0]) {
    Eigen::Matrix<double, 15, 7> J = Eigen::Matrix<double, 15, 7>::Zero();
    J.block<3, 3>(kP, 0) = -RiT;
    J.block<3, 3>(kP, 3) = so3::skew(u_p);
    J.block<3, 3>(kR, 3) = -JrInv * Rj.transpose() * Ri;
    J.block<3, 3>(kV, 3) = so3::skew(u_v);
    RowMap<15, 7>{jacobians[0]} = sqrt_info_ * J;
  }
  if (jacobians[1]) {
    Eigen::Matrix<double, 15, 9> J = Eigen::Matrix<double, 15, 9>::Zero();
    J.block<3, 3>(kP, 0) = -RiT * dt;
    J.block<3, 3>(kP, 3) = -pre_->J_p_ba();
    J.block<3, 3>(kP, 6) = -pre_->J_p_bg();
    J.block<3, 3>(kR, 6) =
        -JrInv * E.transpose() * so3::right_jacobian(pre_->J_R_bg() * dbg) * pre_->J_R_bg();
    J.block<3, 3>(kV, 0) = -RiT;
    J.block<3, 3>(kV, 3) = -pre_->J_v_ba();
    J.block<3, 3>(kV, 6) = -pre_->J_v_bg();
    J.block<3, 3>(kBa, 3) = -I;
    J.block<3, 3>(kBg, 6) = -I;
    RowMap<15, 9>{jacobians[1]} = sqrt_info_ * J;
  }
  if (jacobians[2]) {
    Eigen::Matrix<double, 15, 7> J = Eigen::Matrix<double, 15, 7>::Zero();
    J.block<3, 3>(kP, 0) = RiT;
    J.block<3, 3>(kR, 3) = JrInv;
    RowMap<15, 7>{jacobians[2]} = sqrt_info_ * J;
  }
  if (jacobians[3]) {
    Eigen::Matrix<double, 15, 9> J = Eigen::Matrix<double, 15, 9>::Zero();
    J.block<3, 3>(kV, 0) = RiT;
    J.block<3, 3>(kBa, 3) = I;
    J.block<3, 3>(kBg, 6) = I;
    RowMap<15, 9>{jacobians[3]} = sqrt_info_ * J;
  }
  return true;
}

// ---- PosePriorFactor
// -----------------------------------------------------------------------------
PosePriorFactor::PosePriorFactor(const Eigen::Vector3d& p0, const Eigen::Quaterniond& q0,
                                 const Eigen::Matrix<double, 6, 1>& sqrt_info_diag)
    : p0_(p0), q0_(q0.normalized()), w_(sqrt_info_diag) {}

bool PosePriorFactor::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  const PoseView P(parameters[0]);
  const Vec3 dtheta = so3::log(q0_.conjugate() * P.q);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = P.p - p0_;
  r.tail<3>() = dtheta;
  r = w_.asDiagonal() * r;
  if (jacobians && jacobians[0]) {
    Eigen::Matrix<double, 6, 7> J = Eigen::Matrix<double, 6, 7>::Zero();
    J.block<3, 3>(0, 0).setIdentity();
    J.block<3, 3>(3, 3) = so3::right_jacobian_inv(dtheta);
    RowMap<6, 7>{jacobians[0]} = w_.asDiagonal() * J;
  }
  return true;
}

// ---- SmoothMotionFactor
// ---------------------------------------------------------------------------
SmoothMotionFactor::SmoothMotionFactor(double dt1_s, double dt2_s, double w_p, double w_r)
    : dt1_(dt1_s), dt2_(dt2_s), w_p_(w_p), w_r_(w_r) {}

bool SmoothMotionFactor::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  const PoseView A(parameters[0]), B(parameters[1]), C(parameters[2]);
  const Eigen::Quaterniond q_ab = A.q.conjugate() * B.q, q_bc = B.q.conjugate() * C.q;
  const Vec3 phi1 = so3::log(q_ab), phi2 = so3::log(q_bc);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = w_p_ * ((C.p - B.p) / dt2_ - (B.p - A.p) / dt1_);
  r.tail<3>() = w_r_ * (phi2 / dt2_ - phi1 / dt1_);
  if (!jacobians) return true;
  // d Log(R_i^T R_j) / d theta_j = Jr^-1(phi), / d theta_i = -Jr^-1(phi) R_ij^T.
  const Mat3 J1 = so3::right_jacobian_inv(phi1), J2 = so3::right_jacobian_inv(phi2);
  const Mat3 R_ab_t = q_ab.toRotationMatrix().transpose();
  const Mat3 R_bc_t = q_bc.toRotationMatrix().transpose();
  const Mat3 I = Mat3::Identity();
  auto fill = [&](int k, double dp, const Mat3& dr) {
    if (!jacobians[k]) return;
    RowMap<6, 7> J(jacobians[k]);
    J.setZero();
    J.block<3, 3>(0, 0) = w_p_ * dp * I;
    J.block<3, 3>(3, 3) = w_r_ * dr;
  };
  fill(0, 1.0 / dt1_, (J1 * R_ab_t) / dt1_);
  fill(1, -1.0 / dt2_ - 1.0 / dt1_, (-J2 * R_bc_t) / dt2_ - J1 / dt1_);
  fill(2, 1.0 / dt2_, J2 / dt2_);
  return true;
}

// ---- YawPositionPriorFactor / BiasPriorFactor
// -----------------------------------------------------------------------
YawPositionPriorFactor::YawPositionPriorFactor(const Eigen::Vector3d& p0,
                                               const Eigen::Quaterniond& q0, double w_p,
                                               double w_yaw)
    : p0_(p0), R0_(q0.normalized().toRotationMatrix()), w_p_(w_p), w_yaw_(w_yaw) {}

bool YawPositionPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                      double** jacobians) const {
  const PoseView P(parameters[0]);
  const Mat3 R = P.q.normalized().toRotationMatrix();
  const Vec3 e = so3::log(Mat3(R * R0_.transpose()));
  Eigen::Map<Eigen::Matrix<double, 4, 1>> r(residuals);
  r.head<3>() = w_p_ * (P.p - p0_);
  r(3) = w_yaw_ * e.z();
  if (jacobians && jacobians[0]) {
    Eigen::Matrix<double, 4, 7> J = Eigen::Matrix<double, 4, 7>::Zero();
    J.block<3, 3>(0, 0) = w_p_ * Mat3::Identity();
    // Jl^-1(e) = Jr^-1(-e).
    const Mat3 de = so3::right_jacobian_inv(-e) * R;
    J.block<1, 3>(3, 3) = w_yaw_ * de.row(2);
    RowMap<4, 7>{jacobians[0]} = J;
  }
  return true;
}

BiasPriorFactor::BiasPriorFactor(const Eigen::Vector3d& ba0, const Eigen::Vector3d& bg0,
                                 double sigma_a, double sigma_g)
    : ba0_(ba0), bg0_(bg0), wa_(1.0 / sigma_a), wg_(1.0 / sigma_g) {}

bool BiasPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(parameters[0]);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = wa_ * (sb.segment<3>(3) - ba0_);
  r.tail<3>() = wg_ * (sb.segment<3>(6) - bg0_);
  if (jacobians && jacobians[0]) {
    RowMap<6, 9> J{jacobians[0]};
    J.setZero();
    J.block<3, 3>(0, 3) = wa_ * Mat3::Identity();
    J.block<3, 3>(3, 6) = wg_ * Mat3::Identity();
  }
  return true;
}

VelocityPriorFactor::VelocityPriorFactor(const Eigen::Vector3d& v0, double sigma)
    : v0_(v0), w_(1.0 / sigma) {}

bool VelocityPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(parameters[0]);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = w_ * (sb.head<3>() - v0_);
  if (jacobians && jacobians[0]) {
    RowMap<3, 9> J{jacobians[0]};
    J.setZero();
    J.block<3, 3>(0, 0) = w_ * Mat3::Identity();
  }
  return true;
}

// ---- MarginalizationFactor
// -----------------------------------------------------------------------
int MarginalPrior::tangent_dim() const {
  int n = 0;
  for (int s : sizes) n += tangent_size(s);
  return n;
}

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const MarginalPrior> prior)
    : prior_(std::move(prior)) {
  for (int s : prior_->sizes) mutable_parameter_block_sizes()->push_back(s);
  set_num_residuals(static_cast<int>(prior_->r0.size()));
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  const auto& P = *prior_;
  const int n = P.tangent_dim();
  const int m = static_cast<int>(P.r0.size());
  Eigen::VectorXd dx(n);
  std::vector<Mat3> jr_inv(P.sizes.size(), Mat3::Identity());
  int off = 0;
  for (std::size_t k = 0; k < P.sizes.size(); ++k) {
    const int s = P.sizes[k];
    if (s == kPoseSize) {
      const PoseView X(parameters[k]), X0(P.x0[k].data());
      dx.segment<3>(off) = X.p - X0.p;
      const Vec3 dth = so3::log(X0.q.conjugate() * X.q);
      dx.segment<3>(off + 3) = dth;
      jr_inv[k] = so3::right_jacobian_inv(dth);
    } else {
      dx.segment(off, s) = Eigen::Map<const Eigen::VectorXd>(parameters[k], s) - P.x0[k];
    }
    off += tangent_size(s);
  }
  Eigen::Map<Eigen::VectorXd>(residuals, m) = P.r0 + P.J * dx;
  if (!jacobians) return true;
  off = 0;
  for (std::size_t k = 0; k < P.sizes.size(); ++k) {
    const int s = P.sizes[k];
    const int t = tangent_size(s);
    if (jacobians[k]) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
          jacobians[k], m, s);
      J.setZero();
      if (s == kPoseSize) {
        J.leftCols<3>() = P.J.middleCols(off, 3);
        J.middleCols<3>(3) = P.J.middleCols(off + 3, 3) * jr_inv[k];
      } else {
        J = P.J.middleCols(off, t);
      }
    }
    off += t;
  }
  return true;
}

}  // namespace aquaev::backend
