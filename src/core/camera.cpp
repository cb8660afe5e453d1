#include "aquaev/core/camera.hpp"

#include <cmath>
#include <stdexcept>

namespace aquaev {

namespace {
constexpr double kMinDepth = 1e-9;
constexpr int kMaxUndistortIterations = 30;
constexpr double kUndistortTolerance = 1e-12;

/// Inverts `distort` by Gauss-Newton from the distorted point itself.
template <class Model>
bool invert_distortion(const Model& m, const Eigen::Vector2d& xd, Eigen::Vector2d& xn) {
  xn = xd;
  for (int i = 0; i < kMaxUndistortIterations; ++i) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = m.distort(xn, &J) - xd;
    if (r.squaredNorm() < kUndistortTolerance * kUndistortTolerance) return true;
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    xn -= J.inverse() * r;
    if (!xn.allFinite()) return false;
  }
  Eigen::Matrix2d J;
  return (m.distort(xn, &J) - xd).norm() < 1e-8;
}
}  // namespace

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = fx_;
  K(1, 1) = fy_;
  K(0, 2) = cx_;
  K(1, 2) = cy_;
  return K;
}

bool CameraModel::undistort(const Eigen::Vector2d& uv, Eigen::Vector2d& xn) const {
  Eigen::Vector3d b;
  if (!unproject(uv, b) || b.z() <= kMinDepth) return false;
  xn = b.head<2>() / b.z();
  return true;
}

bool CameraModel::undistort_pixel(const Eigen::Vector2d& uv, Eigen::Vector2d& uv_u) const {
  Eigen::Vector2d xn;
  if (!undistort(uv, xn)) return false;
  uv_u = {fx_ * xn.x() + cx_, fy_ * xn.y() + cy_};
  return true;
}

// ---- pinhole + radial-tangential ---------------------------------------------------------------

PinholeRadtan::PinholeRadtan(int width, int height, double fx, double fy, double cx, double cy,
                             std::vector<double> coeffs)
    : CameraModel(width, height, fx, fy, cx, cy) {
  if (!(fx > 0 && fy > 0) || width <= 0 || height <= 0) {
    throw std::invalid_argument("pinhole-radtan: focal lengths and image size must be positive");
  }
  if (!coeffs.empty() && coeffs.size() != 4 && coeffs.size() != 5) {
    throw std::invalid_argument("radtan distortion needs 4 or 5 coefficients (k1 k2 p1 p2 [k3])");
  }
  if (coeffs.size() >= 4) {
    k1_ = coeffs[0];
    k2_ = coeffs[1];
    p1_ = coeffs[2];
    p2_ = coeffs[3];
  }
  if (coeffs.size() == 5) {
    k3_ = coeffs[4];
    has_k3_ = true;
  }
}

std::unique_ptr<CameraModel> PinholeRadtan::clone() const {
  return std::make_unique<PinholeRadtan>(*this);
}

std::vector<double> PinholeRadtan::distortion() const {
  if (has_k3_) return {k1_, k2_, p1_, p2_, k3_};
  return {k1_, k2_, p1_, p2_};
}

Eigen::Vector2d PinholeRadtan::distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const {
  const double x = xn.x(), y = xn.y();
  const double x2 = x * x, y2 = y * y, xy = x * y, r2 = x2 + y2;
  const double radial = 1.0 + r2 * (k1_ + r2 * (k2_ + r2 * k3_));
  const Eigen::Vector2d out(x * radial + 2.0 * p1_ * xy + p2_ * (r2 + 2.0 * x2),
                            y * radial + p1_ * (r2 + 2.0 * y2) + 2.0 * p2_ * xy);
  if (J) {
    // d(radial)/d(r2), then chain through r2 = x^2 + y^2.
    const double dradial = k1_ + r2 * (2.0 * k2_ + 3.0 * k3_ * r2);
    (*J)(0, 0) = radial + 2.0 * x2 * dradial + 2.0 * p1_ * y + 6.0 * p2_ * x;
    (*J)(0, 1) = 2.0 * xy * dradial + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*J)(1, 0) = 2.0 * xy * dradial + 2.0 * p1_ * x + 2.0 * p2_ * y;
    (*J)(1, 1) = radial + 2.0 * y2 * dradial + 6.0 * p1_ * y + 2.0 * p2_ * x;
  }
  return out;
}

bool PinholeRadtan::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                            Eigen::Matrix<double, 2, 3>* J) const {
  if (!(p_c.z() > kMinDepth)) return false;
  const double iz = 1.0 / p_c.z();
  const Eigen::Vector2d xn(p_c.x() * iz, p_c.y() * iz);
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d xd = distort(xn, J ? &Jd : nullptr);
  uv = {fx_ * xd.x() + cx_, fy_ * xd.y() + cy_};
  if (J) {
    Eigen::Matrix<double, 2, 3> Jn;
    Jn << iz, 0.0, -xn.x() * iz, 0.0, iz, -xn.y() * iz;
    const Eigen::Matrix2d F = Eigen::Vector2d(fx_, fy_).asDiagonal();
    *J = F * Jd * Jn;
  }
  return true;
}

bool PinholeRadtan::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const {
  const Eigen::Vector2d xd((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  Eigen::Vector2d xn;
  if (!invert_distortion(*this, xd, xn)) return false;
  bearing = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  return true;
}

// ---- equidistant (Kannala-Brandt) --------------------------------------------------------------

PinholeEquidistant::PinholeEquidistant(int width, int height, double fx, double fy, double cx,
                                       double cy, std::vector<double> coeffs)
    : CameraModel(width, height, fx, fy, cx, cy) {
  if (!(fx > 0 && fy > 0) || width <= 0 || height <= 0) {
    throw std::invalid_argument("pinhole-equi: focal lengths and image size must be positive");
  }
  if (coeffs.size() != 4) {
    throw std::invalid_argument("equidistant distortion needs 4 coefficients (k1 k2 k3 k4)");
  }
  k1_ = coeffs[0];
  k2_ = coeffs[1];
  k3_ = coeffs[2];
  k4_ = coeffs[3];
}

std::unique_ptr<CameraModel> PinholeEquidistant::clone() const {
  return std::make_unique<PinholeEquidistant>(*this);
}

std::vector<double> PinholeEquidistant::distortion() const { return {k1_, k2_, k3_, k4_}; }

Eigen::Vector2d PinholeEquidistant::distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const {
  const double r2 = xn.squaredNorm();
  const double r = std::sqrt(r2);
  if (r < 1e-10) {
    // Near the axis theta_d / r -> 1 and the map is the identity to first order.
    if (J) J->setIdentity();
    return xn;
  }
  const double th = std::atan(r);
  const double th2 = th * th;
  const double poly = 1.0 + th2 * (k1_ + th2 * (k2_ + th2 * (k3_ + th2 * k4_)));
  const double thd = th * poly;
  const double s = thd / r;
  if (J) {
    // d(thd)/d(th) = 1 + 3k1 th^2 + 5k2 th^4 + 7k3 th^6 + 9k4 th^8; d(th)/dr = 1/(1+r^2).
    const double dthd_dth =
        1.0 + th2 * (3.0 * k1_ + th2 * (5.0 * k2_ + th2 * (7.0 * k3_ + th2 * 9.0 * k4_)));
    const double dthd_dr = dthd_dth / (1.0 + r2);
    const double ds_dr = (dthd_dr * r - thd) / r2;
    // out = s(r) * xn, dr/dxn = xn^T / r.
    *J = s * Eigen::Matrix2d::Identity() + (ds_dr / r) * xn * xn.transpose();
  }
  return s * xn;
}

bool PinholeEquidistant::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                                 Eigen::Matrix<double, 2, 3>* J) const {
  if (!(p_c.z() > kMinDepth)) return false;
  const double iz = 1.0 / p_c.z();
  const Eigen::Vector2d xn(p_c.x() * iz, p_c.y() * iz);
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d xd = distort(xn, J ? &Jd : nullptr);
  uv = {fx_ * xd.x() + cx_, fy_ * xd.y() + cy_};
  if (J) {
    Eigen::Matrix<double, 2, 3> Jn;
    Jn << iz, 0.0, -xn.x() * iz, 0.0, iz, -xn.y() * iz;
    *J = Eigen::Vector2d(fx_, fy_).asDiagonal() * Jd * Jn;
  }
  return true;
}

bool PinholeEquidistant::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const {
  const Eigen::Vector2d xd((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  Eigen::Vector2d xn;
  if (!invert_distortion(*this, xd, xn)) return false;
  bearing = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  return true;
}

}  // namespace aquaev
