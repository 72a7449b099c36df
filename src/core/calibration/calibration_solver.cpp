// GCC 12 warns inside Eigen's Householder products (JacobiSVD's QR preconditioner, householderQ()) that a
// temporary "may be used uninitialized": a known false positive of its inliner on Eigen 3.4, not our code.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "stereo_terrain_mapping/core/calibration/calibration_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace stm {

using VecN = Eigen::Matrix<double, CameraModel::kNumParams, 1>;

std::array<bool, CameraModel::kNumParams> SolverOptions::defaultFree() {
  std::array<bool, CameraModel::kNumParams> f{};
  using namespace cam_param;
  for (int i : {kX, kY, kZ, kRoll, kPitch, kYaw, kFx, kFy, kX0, kY0, kK1, kK2, kP1, kP2}) f[i] = true;
  return f;
}

std::array<bool, CameraModel::kNumParams> SolverOptions::poseOnly() {
  std::array<bool, CameraModel::kNumParams> f{};
  for (int i = 0; i < 6; ++i) f[i] = true;
  return f;
}

namespace {

// Principal axes of the points: singular values of the centred cloud, largest first.
Eigen::Vector3d spread(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov / static_cast<double>(points.size()));
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  return {ev[2], ev[1], ev[0]};
}

bool anyIntrinsicFree(const SolverOptions& o) {
  for (int i = 6; i < CameraModel::kNumParams; ++i)
    if (o.free[i]) return true;
  return false;
}

}  // namespace

bool directLinearTransform(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                           CameraModel* model, std::string* why) {
  const std::size_t n = points.size();
  if (n < 6) {
    *why = "the direct linear transform needs at least 6 samples";
    return false;
  }
  // Hartley's normalisation, for a well-conditioned system.
  Eigen::Vector3d c3 = Eigen::Vector3d::Zero();
  Eigen::Vector2d c2 = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) c3 += points[i], c2 += pixels[i];
  c3 /= n;
  c2 /= n;
  double s3 = 0.0, s2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) s3 += (points[i] - c3).norm(), s2 += (pixels[i] - c2).norm();
  s3 = std::sqrt(3.0) * n / std::max(s3, 1e-12);
  s2 = std::sqrt(2.0) * n / std::max(s2, 1e-12);
  Eigen::MatrixXd A(2 * n, 12);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d X = (points[i] - c3) * s3;
    const Eigen::Vector2d x = (pixels[i] - c2) * s2;
    const Eigen::Vector4d Xh(X.x(), X.y(), X.z(), 1.0);
    A.row(2 * i) << Xh.transpose(), Eigen::RowVector4d::Zero(), -x.x() * Xh.transpose();
    A.row(2 * i + 1) << Eigen::RowVector4d::Zero(), Xh.transpose(), -x.y() * Xh.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv[10] < 1e-9 * sv[0]) {
    *why = "the direct linear transform is degenerate (samples coplanar or collinear)";
    return false;
  }
  const Eigen::VectorXd p = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  Eigen::Matrix3d T2 = Eigen::Matrix3d::Identity();
  T2(0, 0) = T2(1, 1) = s2;
  T2(0, 2) = -s2 * c2.x();
  T2(1, 2) = -s2 * c2.y();
  Eigen::Matrix4d T3 = Eigen::Matrix4d::Identity();
  T3.topLeftCorner<3, 3>() *= s3;
  T3.topRightCorner<3, 1>() = -s3 * c3;
  Eigen::Matrix<double, 3, 4> P = T2.inverse() * Pn * T3;
  Eigen::Matrix3d M = P.leftCols<3>();
  if (M.determinant() < 0) {
    P = -P;
    M = -M;
  }
  // RQ decomposition of M = K R through a QR of the row- and column-reversed transpose.
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J(0, 2) = J(1, 1) = J(2, 0) = 1.0;
  Eigen::HouseholderQR<Eigen::Matrix3d> qr((J * M).transpose());
  Eigen::Matrix3d Q = qr.householderQ();
  Eigen::Matrix3d R = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d K = J * R.transpose() * J;
  Eigen::Matrix3d Rot = J * Q.transpose();
  // Positive diagonal of K.
  for (int i = 0; i < 3; ++i) {
    if (K(i, i) < 0) {
      K.col(i) *= -1.0;
      Rot.row(i) *= -1.0;
    }
  }
  if (Rot.determinant() < 0) {
    *why = "the direct linear transform gave a reflection";
    return false;
  }
  const Eigen::Vector3d t = K.inverse() * P.col(3);  // P = K [R | t] with K's scale still in it
  K /= K(2, 2);
  Eigen::Isometry3d T_cam_ref = Eigen::Isometry3d::Identity();
  T_cam_ref.linear() = Rot;
  T_cam_ref.translation() = t;
  // The points must lie in front of the camera.
  int in_front = 0;
  for (const auto& X : points) in_front += (T_cam_ref * X).z() > 0 ? 1 : 0;
  if (in_front < static_cast<int>(n) / 2) {
    *why = "the direct linear transform put the samples behind the camera";
    return false;
  }
  model->setPose(T_cam_ref.inverse());
  model->fx = K(0, 0);
  model->fy = K(1, 1);
  model->skew = K(0, 1);
  model->x0 = K(0, 2);
  model->y0 = K(1, 2);
  return true;
}

CameraSolution solveCamera(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                           const CameraModel& initial, bool use_initial, const SolverOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CameraSolution sol;
  sol.model = initial;
  sol.samples = static_cast<int>(points.size());
  std::vector<int> free_idx;
  for (int i = 0; i < CameraModel::kNumParams; ++i)
    if (options.free[i]) free_idx.push_back(i);
  const int nf = static_cast<int>(free_idx.size());
  const std::size_t n = points.size();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  // The sample geometry first.
  const std::size_t needed = std::max<std::size_t>(options.min_samples, 3 * nf / 2 + 1);
  if (n != pixels.size() || n < needed) {
    sol.error = "too few samples: " + std::to_string(n) + ", need at least " + std::to_string(needed) + " for " +
                std::to_string(nf) + " free parameters";
    return sol;
  }
  const Eigen::Vector3d s = spread(points);
  if (s[0] < 1e-6 || s[1] < options.min_spread_ratio * s[0]) {
    sol.error = "the samples lie on a line (principal spreads " + std::to_string(s[0]) + ", " + std::to_string(s[1]) +
                " m): the rotation about it and the intrinsics are not observable; move the marker in more than one direction";
    return sol;
  }
  if (s[2] < options.min_spread_ratio * s[0] && (anyIntrinsicFree(options) || !use_initial)) {
    sol.error = "the samples lie on a plane (thickness " + std::to_string(s[2]) + " m against " + std::to_string(s[0]) +
                " m): with free intrinsics, focal length and distance are not separable from one view; move the "
                "marker in depth too, or solve for the pose only with intrinsics given";
    return sol;
  }
  if (!use_initial) {
    std::string why;
    CameraModel dlt = initial;
    if (!directLinearTransform(points, pixels, &dlt, &why)) {
      sol.error = why;
      return sol;
    }
    // Only the free parameters come from the DLT.
    const VecN vi = initial.toVector(), vd = dlt.toVector();
    VecN v = vi;
    for (int i : free_idx) v[i] = vd[i];
    sol.model = CameraModel::fromVector(v);
  }

  VecN params = sol.model.toVector();
  auto residuals = [&](const VecN& v, Eigen::VectorXd* r) {
    const CameraModel m = CameraModel::fromVector(v);
    r->resize(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Vector2d uv;
      if (!m.project(points[i], &uv)) uv = pixels[i] + Eigen::Vector2d(1e3, 1e3);  // behind: a large residual
      r->segment<2>(2 * i) = uv - pixels[i];
    }
  };
  auto jacobian = [&](const VecN& v, Eigen::MatrixXd* J) {
    J->resize(2 * n, nf);
    Eigen::VectorXd rp, rm;
    for (int k = 0; k < nf; ++k) {
      const int i = free_idx[k];
      const double h = 1e-6 * std::max(1.0, std::abs(v[i]));
      VecN vp = v, vm = v;
      vp[i] += h;
      vm[i] -= h;
      residuals(vp, &rp);
      residuals(vm, &rm);
      J->col(k) = (rp - rm) / (2.0 * h);
    }
  };
  auto weights = [&](const Eigen::VectorXd& r, Eigen::VectorXd* w) {
    w->setOnes(2 * n);
    if (options.huber_px <= 0.0) return;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = r.segment<2>(2 * i).norm();
      if (e > options.huber_px) (*w)[2 * i] = (*w)[2 * i + 1] = options.huber_px / e;
    }
  };
  auto cost = [&](const Eigen::VectorXd& r, const Eigen::VectorXd& w) { return r.dot(w.cwiseProduct(r)); };

  Eigen::VectorXd r, w, r_new, w_new;
  Eigen::MatrixXd J;
  residuals(params, &r);
  weights(r, &w);
  double c = cost(r, w);
  double lambda = 1e-3;
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    jacobian(params, &J);
    const Eigen::MatrixXd H = J.transpose() * w.asDiagonal() * J;
    const Eigen::VectorXd g = J.transpose() * w.cwiseProduct(r);
    bool improved = false, converged = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd delta = A.ldlt().solve(-g);
      VecN candidate = params;
      for (int k = 0; k < nf; ++k) candidate[free_idx[k]] += delta[k];
      residuals(candidate, &r_new);
      weights(r_new, &w_new);
      const double c_new = cost(r_new, w_new);
      if (std::isfinite(c_new) && c_new < c) {
        const double rel = (c - c_new) / std::max(c, 1e-30);
        params = candidate;
        r = r_new;
        w = w_new;
        c = c_new;
        lambda = std::max(1e-12, lambda / 3.0);
        improved = true;
        if (rel < 1e-10) converged = true;
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved || converged) break;  // no step lowers the cost, or none by much: a minimum
  }
  sol.iterations = std::min(it + 1, options.max_iterations);
  sol.model = CameraModel::fromVector(params);

  // Fit statistics and observability from the final Jacobian.
  jacobian(params, &J);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = r.segment<2>(2 * i).norm();
    sum += e * e;
    sol.max_px = std::max(sol.max_px, e);
  }
  sol.rms_px = std::sqrt(sum / n);
  Eigen::VectorXd scale = J.colwise().norm().transpose();
  for (int k = 0; k < nf; ++k) scale[k] = scale[k] > 0 ? scale[k] : 1.0;
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv[nf - 1] < options.min_singular_ratio * sv[0]) {
    const Eigen::VectorXd v = svd.matrixV().col(nf - 1);
    std::string names;
    for (int k = 0; k < nf; ++k) {
      if (std::abs(v[k]) > 0.2) names += std::string(names.empty() ? "" : ", ") + CameraModel::parameterNames()[free_idx[k]];
    }
    sol.error = "the samples do not constrain " + names + " (they move together without changing the images; "
                "scaled singular value ratio " + std::to_string(sv[nf - 1] / sv[0]) +
                "): cover more of the image and of the depth range, or fix them";
    sol.seconds = seconds();
    return sol;
  }
  const double dof = std::max(1.0, static_cast<double>(2 * n) - nf);
  const double sigma2 = r.squaredNorm() / dof;
  const Eigen::MatrixXd Hs = Js.transpose() * Js;
  const Eigen::MatrixXd cov = sigma2 * Hs.inverse();
  for (int k = 0; k < nf; ++k) sol.stddev[free_idx[k]] = std::sqrt(std::max(0.0, cov(k, k))) / scale[k];
  sol.ok = true;
  sol.seconds = seconds();
  return sol;
}

StereoSolution solveStereo(const std::vector<CalibrationSample>& samples, const CameraModel& initial_left,
                           const CameraModel& initial_right, bool use_initial, const SolverOptions& options) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> left, right;
  for (const auto& s : samples) {
    points.push_back(s.p_ref);
    left.push_back(s.uv_left);
    right.push_back(s.uv_right);
  }
  StereoSolution sol;
  sol.left = solveCamera(points, left, initial_left, use_initial, options);
  sol.right = solveCamera(points, right, initial_right, use_initial, options);
  return sol;
}

std::vector<CalibrationSample> readSamplesFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read samples file " + path);
  std::vector<CalibrationSample> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    CalibrationSample s;
    std::string extra;
    if (!(ss >> s.uv_right.x() >> s.uv_right.y() >> s.uv_left.x() >> s.uv_left.y() >> s.p_ref.x() >> s.p_ref.y() >>
          s.p_ref.z()) ||
        (ss >> extra))
      throw std::runtime_error(path + ":" + std::to_string(number) + ": expected 7 numbers 'u_r v_r u_l v_l x y z'");
    if (!s.uv_right.allFinite() || !s.uv_left.allFinite() || !s.p_ref.allFinite())
      throw std::runtime_error(path + ":" + std::to_string(number) + ": not a finite number");
    out.push_back(s);
  }
  return out;
}

void writeSamplesFile(const std::string& path, const std::vector<CalibrationSample>& samples) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write samples file " + path);
  out << "# u_r v_r u_l v_l (px) x y z (m, marker in the reference frame)\n";
  out.precision(10);
  for (const auto& s : samples)
    out << s.uv_right.x() << ' ' << s.uv_right.y() << ' ' << s.uv_left.x() << ' ' << s.uv_left.y() << ' ' << s.p_ref.x()
        << ' ' << s.p_ref.y() << ' ' << s.p_ref.z() << '\n';
}

}  // namespace stm
