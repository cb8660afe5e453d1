#include "aquaev/core/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "aquaev/core/error.hpp"

namespace aquaev {

namespace {
constexpr double kMinDepth = 1e-9;
constexpr int kMaxUndistortIterations = 50;
constexpr double kUndistortTolerance = 1e-12;  // on the distorted normalized residual
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFoldMargin = 1.05;  // see PinholeRadtan::unproject

/// Inverts `distort` by damped Gauss-Newton from the distorted point itself; rejects solutions
/// beyond the model's monotonic radius (they would be the folded-back branch).
template <class Model>
bool invert_distortion(const Model& m, const Eigen::Vector2d& xd, Eigen::Vector2d& xn) {
  xn = xd;
  Eigen::Matrix2d J;
  Eigen::Vector2d r = m.distort(xn, &J) - xd;
  for (int i = 0; i < kMaxUndistortIterations && r.norm() > kUndistortTolerance; ++i) {
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    const Eigen::Vector2d step = J.inverse() * r;
    // Backtrack when a full step increases the residual (strong distortion near the border).
    double alpha = 1.0;
    Eigen::Vector2d x_new, r_new;
    Eigen::Matrix2d J_new;
    for (int k = 0; k < 20; ++k, alpha *= 0.5) {
      x_new = xn - alpha * step;
      r_new = m.distort(x_new, &J_new) - xd;
      if (r_new.norm() < r.norm()) break;
    }
    xn = x_new;
    r = r_new;
    J = J_new;
    if (!xn.allFinite()) return false;
  }
  return r.norm() < 1e-9 && xn.norm() <= m.max_normalized_radius();
}

/// First root of a function f(x) > 0 on (x0, x1] found by a geometric scan then bisection; +inf
/// when f stays positive. Used to find where a distortion polynomial stops growing.
template <class F>
double first_non_positive(F f, double x0, double x1, double factor) {
  double lo = x0;
  for (double x = x0 * factor; x <= x1; x *= factor) {
    if (f(x) <= 0.0) {
      double a = lo, b = x;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (a + b);
        (f(mid) > 0.0 ? a : b) = mid;
      }
      return a;
    }
    lo = x;
  }
  return kInf;
}

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return "[" + s + "]";
}
}  // namespace

void CameraModel::validate(const char* model, const std::vector<double>& coeffs) const {
  if (width_ <= 0 || height_ <= 0) {
    throw InputError(std::string(model) + ": image size must be positive, got " +
                     std::to_string(width_) + "x" + std::to_string(height_));
  }
  if (!(fx_ > 0 && fy_ > 0 && std::isfinite(fx_) && std::isfinite(fy_) && std::isfinite(cx_) &&
        std::isfinite(cy_))) {
    throw InputError(std::string(model) +
                     ": focal lengths must be positive and intrinsics finite, got " +
                     list({fx_, fy_, cx_, cy_}));
  }
  for (double c : coeffs) {
    if (!std::isfinite(c)) {
      throw InputError(std::string(model) + ": distortion coefficients must be finite, got " +
                       list(coeffs));
    }
  }
}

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
  validate("pinhole-radtan", coeffs);
  if (!coeffs.empty() && coeffs.size() != 4 && coeffs.size() != 5) {
    throw InputError(
        "pinhole-radtan: distortion needs 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " +
        std::to_string(coeffs.size()));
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
  // d(r * radial(r^2))/dr = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 (tangential terms neglected).
  max_radius_ = first_non_positive(
      [this](double r) {
        const double r2 = r * r;
        return 1.0 + r2 * (3.0 * k1_ + r2 * (5.0 * k2_ + r2 * 7.0 * k3_));
      },
      1e-4, 1e4, 1.0005);
  if (std::isfinite(max_radius_)) {
    const double r2 = max_radius_ * max_radius_;
    max_distorted_radius_ = max_radius_ * (1.0 + r2 * (k1_ + r2 * (k2_ + r2 * k3_)));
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
  if (!(p_c.z() > kMinDepth) || !p_c.allFinite()) return false;
  const double iz = 1.0 / p_c.z();
  const Eigen::Vector2d xn(p_c.x() * iz, p_c.y() * iz);
  if (!(xn.norm() <= max_radius_)) return false;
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
  // Fast rejection of pixels no valid ray reaches (radial bound plus a margin for tangential
  // terms).
  if (!(xd.norm() <= kFoldMargin * max_distorted_radius_)) return false;
  Eigen::Vector2d xn;
  if (!invert_distortion(*this, xd, xn)) return false;
  bearing = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  return true;
}

// ---- equidistant (Kannala-Brandt) --------------------------------------------------------------

PinholeEquidistant::PinholeEquidistant(int width, int height, double fx, double fy, double cx,
                                       double cy, std::vector<double> coeffs)
    : CameraModel(width, height, fx, fy, cx, cy) {
  validate("pinhole-equi", coeffs);
  if (coeffs.size() != 4) {
    throw InputError("pinhole-equi: distortion needs 4 coefficients (k1 k2 k3 k4), got " +
                     std::to_string(coeffs.size()));
  }
  k1_ = coeffs[0];
  k2_ = coeffs[1];
  k3_ = coeffs[2];
  k4_ = coeffs[3];
  // theta_d(theta) must grow on [0, theta_max); a pinhole ray has theta < pi/2.
  max_theta_ = std::min(
      first_non_positive([this](double th) { return dthd_dth(th); }, 1e-4, M_PI / 2, 1.0002),
      M_PI / 2);
  max_radius_ = max_theta_ < M_PI / 2 ? std::tan(max_theta_) : kInf;
}

double PinholeEquidistant::dthd_dth(double th) const {
  const double th2 = th * th;
  return 1.0 + th2 * (3.0 * k1_ + th2 * (5.0 * k2_ + th2 * (7.0 * k3_ + th2 * 9.0 * k4_)));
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
    const double dthd_dr = dthd_dth(th) / (1.0 + r2);
    const double ds_dr = (dthd_dr * r - thd) / r2;
    // out = s(r) * xn, dr/dxn = xn^T / r.
    *J = s * Eigen::Matrix2d::Identity() + (ds_dr / r) * xn * xn.transpose();
  }
  return s * xn;
}

bool PinholeEquidistant::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                                 Eigen::Matrix<double, 2, 3>* J) const {
  if (!(p_c.z() > kMinDepth) || !p_c.allFinite()) return false;
  const double iz = 1.0 / p_c.z();
  const Eigen::Vector2d xn(p_c.x() * iz, p_c.y() * iz);
  if (!(xn.norm() <= max_radius_)) return false;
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
  if (!xd.allFinite()) return false;
  const double thd = xd.norm();
  if (thd < 1e-12) {
    bearing = Eigen::Vector3d(xd.x(), xd.y(), 1.0).normalized();
    return true;
  }
  // Solve theta (1 + k1 theta^2 + ... + k4 theta^8) = theta_d by Newton on [0, max_theta).
  double th = std::min(thd, 0.5 * (M_PI / 2));
  bool converged = false;
  for (int i = 0; i < kMaxUndistortIterations; ++i) {
    const double th2 = th * th;
    const double f = th * (1.0 + th2 * (k1_ + th2 * (k2_ + th2 * (k3_ + th2 * k4_)))) - thd;
    if (std::abs(f) < kUndistortTolerance) {
      converged = true;
      break;
    }
    const double d = dthd_dth(th);
    if (!(d > 0)) return false;
    th = std::clamp(th - f / d, 0.0, max_theta_);
  }
  if (!converged || !(th < max_theta_) || th >= M_PI / 2) return false;
  // Direction of xd, polar angle theta.
  const Eigen::Vector2d dir = xd / thd;
  bearing = Eigen::Vector3d(std::sin(th) * dir.x(), std::sin(th) * dir.y(), std::cos(th));
  return true;
}

// ---- factory and tables ---------------------------------------------------------------------

std::unique_ptr<CameraModel> make_camera(const std::string& distortion_model, int width, int height,
                                         const std::vector<double>& intrinsics,
                                         const std::vector<double>& coeffs) {
  if (intrinsics.size() != 4) {
    throw InputError("camera intrinsics need 4 values [fu, fv, pu, pv], got " +
                     std::to_string(intrinsics.size()));
  }
  const double fu = intrinsics[0], fv = intrinsics[1], pu = intrinsics[2], pv = intrinsics[3];
  if (distortion_model == "radtan") {
    return std::make_unique<PinholeRadtan>(width, height, fu, fv, pu, pv, coeffs);
  }
  if (distortion_model == "equidistant" || distortion_model == "equi") {
    return std::make_unique<PinholeEquidistant>(width, height, fu, fv, pu, pv, coeffs);
  }
  if (distortion_model == "none") {
    for (double c : coeffs) {
      if (c != 0.0) throw InputError("distortion_model none needs zero (or no) coefficients");
    }
    return std::make_unique<PinholeRadtan>(width, height, fu, fv, pu, pv,
                                           std::vector<double>{0, 0, 0, 0});
  }
  throw InputError("unknown distortion_model '" + distortion_model +
                   "' (supported: radtan, equidistant, none)");
}

PixelMap make_undistort_map(const CameraModel& cam, const Eigen::Matrix3d& K_new, int width,
                            int height, const Eigen::Matrix3d& R_cam_new) {
  if (width <= 0 || height <= 0) throw InputError("undistort map: size must be positive");
  PixelMap map{width, height, {}};
  map.xy.assign(2 * static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
                std::numeric_limits<float>::quiet_NaN());
  const Eigen::Matrix3d M = R_cam_new * K_new.inverse();
  for (int row = 0; row < height; ++row) {
    for (int col = 0; col < width; ++col) {
      const Eigen::Vector3d ray = M * Eigen::Vector3d(col, row, 1.0);
      Eigen::Vector2d uv;
      if (!cam.project(ray, uv)) continue;
      const auto i = 2 * (static_cast<std::size_t>(row) * width + col);
      map.xy[i] = static_cast<float>(uv.x());
      map.xy[i + 1] = static_cast<float>(uv.y());
    }
  }
  return map;
}

PixelMap make_unproject_table(const CameraModel& cam) {
  PixelMap map{cam.width(), cam.height(), {}};
  map.xy.assign(2 * static_cast<std::size_t>(cam.width()) * static_cast<std::size_t>(cam.height()),
                std::numeric_limits<float>::quiet_NaN());
  for (int row = 0; row < cam.height(); ++row) {
    for (int col = 0; col < cam.width(); ++col) {
      Eigen::Vector2d xn;
      if (!cam.undistort(Eigen::Vector2d(col, row), xn)) continue;
      const auto i = 2 * (static_cast<std::size_t>(row) * cam.width() + col);
      map.xy[i] = static_cast<float>(xn.x());
      map.xy[i + 1] = static_cast<float>(xn.y());
    }
  }
  return map;
}

}  // namespace aquaev
