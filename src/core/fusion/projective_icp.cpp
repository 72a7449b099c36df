// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen 3.4's tridiagonalisation of fixed 6x6
// matrices (instantiated at the end of this file); the warning is Eigen's, not ours.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "stereo_terrain_mapping/core/fusion/projective_icp.h"

#include "src/core/fusion/fusion_kernels.h"
#include "stereo_terrain_mapping/core/fusion/icp_limit_cycle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>

namespace stm {

namespace {

// Upper triangle of the 6x6 normal matrix (21), the right-hand side (6), residual sum and count.
struct Accumulator {
  double ata[21] = {0};
  double atb[6] = {0};
  double r2 = 0.0;
  int count = 0;
  int overlap = 0;  // pixels with a model surface where they project, paired or not

  void merge(const Accumulator& o) {
    for (int k = 0; k < 21; ++k) ata[k] += o.ata[k];
    for (int a = 0; a < 6; ++a) atb[a] += o.atb[a];
    r2 += o.r2;
    count += o.count;
    overlap += o.overlap;
  }
};

// A batch's sums in float (at most kBatch terms, well within float's precision, summed by
// fusion_kernels::accumulateIcpBatch in vector lanes), added to the double accumulator once per batch.
constexpr int kBatch = 256;

void addBatchSums(const float s[28], int count, Accumulator* acc) {
  for (int k = 0; k < 21; ++k) acc->ata[k] += s[k];
  for (int a = 0; a < 6; ++a) acc->atb[a] += s[21 + a];
  acc->r2 += s[27];
  acc->count += count;
}

// agree_sigmas > 0: the statistics pass (see fusion_kernels::IcpBatch::agree_n2), unweighted.
// T_mw: the model camera's pose inverted, model camera <- world.
Accumulator accumulate(const PackedSurface& cur, const ModelPyramid& model, int level, const Eigen::Isometry3f& T_wc,
                       const Eigen::Isometry3f& T_mw, float dist_gate, float cos_gate, double noise_floor_m,
                       double noise_k, double agree_sigmas = 0.0) {
  const SurfaceLevel& mod = model.levels[level];
  const cv::Mat& mod_packed = model.packed[level];
  const int stripes = std::max(1, std::min(16, (cur.count + kBatch - 1) / kBatch));
  std::vector<Accumulator> parts(stripes);
  fusion_kernels::IcpBatch batch;
  const Eigen::Matrix3f R_wc = T_wc.linear(), R_mw = T_mw.linear();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      batch.R_wc[3 * a + b] = R_wc(a, b);
      batch.R_mw[3 * a + b] = R_mw(a, b);
    }
    batch.t_wc[a] = T_wc.translation()[a];
    batch.t_mw[a] = T_mw.translation()[a];
  }
  batch.fx = static_cast<float>(mod.camera.fx);
  batch.fy = static_cast<float>(mod.camera.fy);
  batch.cx = static_cast<float>(mod.camera.cx);
  batch.cy = static_cast<float>(mod.camera.cy);
  CV_Assert(mod_packed.type() == CV_16SC(6) && mod_packed.size() == mod.vertices.size() && mod_packed.step % 4 == 0);
  batch.model = mod_packed.ptr<int32_t>(0);
  batch.model_cols = mod_packed.cols;
  batch.model_rows = mod_packed.rows;
  batch.model_step = static_cast<int>(mod_packed.step / sizeof(int32_t));
  batch.model_unit = model.packed_unit_m;
  batch.model_normal_unit = 1.0f / ModelPyramid::kPackedNormalScale;
  for (int a = 0; a < 3; ++a) batch.model_centre[a] = static_cast<float>(model.T_world_camera.translation()[a]);
  batch.gate2 = dist_gate * dist_gate;
  batch.noise_floor2 = static_cast<float>(noise_floor_m * noise_floor_m);
  batch.noise_k2 = static_cast<float>(noise_k * noise_k);
  if (agree_sigmas > 0.0) {
    batch.agree_n2 = static_cast<float>(agree_sigmas * agree_sigmas);
    batch.agree_floor2 = batch.noise_floor2;
    batch.agree_k2 = batch.noise_k2;
    batch.noise_floor2 = batch.noise_k2 = 0.0f;  // unweighted: inliers and rms in metres
  }
  batch.cos_gate = cos_gate;
  cv::parallel_for_(cv::Range(0, stripes), [&](const cv::Range& range) {
    fusion_kernels::IcpBatch b = batch;
    for (int s = range.start; s < range.end; ++s) {
      const int i1 = static_cast<int>(static_cast<int64_t>(cur.count) * (s + 1) / stripes);
      for (int i = static_cast<int>(static_cast<int64_t>(cur.count) * s / stripes); i < i1; i += kBatch) {
        b.x = cur.plane(0) + i;
        b.y = cur.plane(1) + i;
        b.z = cur.plane(2) + i;
        b.nx = cur.plane(3) + i;
        b.ny = cur.plane(4) + i;
        b.nz = cur.plane(5) + i;
        b.count = std::min(kBatch, i1 - i);
        float sums[28] = {0.0f};
        const int count = fusion_kernels::accumulateIcpBatch(b, sums, &parts[s].overlap);
        addBatchSums(sums, count, &parts[s]);
      }
    }
  });
  Accumulator total;
  for (const Accumulator& a : parts) total.merge(a);
  return total;
}

static_assert(fusion_kernels::kPackedNormalScale == ModelPyramid::kPackedNormalScale, "one normal scale");

// Nearest (ties to even, as the vector kernel's NearestInt), for |v| <= 32767.
inline int16_t roundToInt16(float v) { return static_cast<int16_t>(std::nearbyint(v)); }

// Normals and vertices of one model level side by side in 16 bits (see ModelPyramid::packed), a vector of
// pixels at a time (fusion_kernels::packModelRow); the row's tail here. On all cores: the level-1 model is
// written each frame (the scalar loop was 3 % of the mapping's samples, 7-Scenes, AVX-512).
void interleave(const SurfaceLevel& level, const Eigen::Vector3f& centre, float unit_m, cv::Mat* packed) {
  packed->create(level.vertices.size(), CV_16SC(6));
  const float inv_unit = 1.0f / unit_m;
  const float c[3] = {centre.x(), centre.y(), centre.z()};
  cv::parallel_for_(cv::Range(0, level.vertices.rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const cv::Vec3f* v = level.vertices.ptr<cv::Vec3f>(y);
      const cv::Vec3f* n = level.normals.ptr<cv::Vec3f>(y);
      const int cols = level.vertices.cols;
      const int done = fusion_kernels::packModelRow(v[0].val, n[0].val, cols, c, inv_unit, packed->ptr<int32_t>(y));
      int16_t* out = packed->ptr<int16_t>(y) + 6 * done;
      for (int x = done; x < cols; ++x, out += 6) {
        const float ox = (v[x][0] - c[0]) * inv_unit, oy = (v[x][1] - c[1]) * inv_unit, oz = (v[x][2] - c[2]) * inv_unit;
        // NaN fails every comparison: no vertex or no normal is no surface, as is a vertex out of range.
        const bool ok = std::fabs(ox) <= 32767.0f && std::fabs(oy) <= 32767.0f && std::fabs(oz) <= 32767.0f &&
                        std::fabs(n[x][0]) <= 1.0f && std::fabs(n[x][1]) <= 1.0f && std::fabs(n[x][2]) <= 1.0f;
        if (!ok) {
          std::fill(out, out + 6, int16_t{0});
          out[0] = ModelPyramid::kPackedNoSurface;
          continue;
        }
        for (int a = 0; a < 3; ++a) out[a] = roundToInt16(n[x][a] * ModelPyramid::kPackedNormalScale);
        out[3] = roundToInt16(ox);
        out[4] = roundToInt16(oy);
        out[5] = roundToInt16(oz);
      }
    }
  });
}

}  // namespace

int countDegenerateDirections(const SurfaceLevel& level, double degenerate_ratio, double* condition) {
  // In row stripes on all cores (each frame's plain-frame test, on the critical path: one core's 0.3 % of
  // stm_fusion_benchmark's samples), a fixed number of them summed in order: the same sum on any pool.
  const int rows = level.vertices.rows;
  constexpr int kStripes = 8;
  std::array<Eigen::Matrix<double, 6, 6>, kStripes> parts;
  cv::parallel_for_(cv::Range(0, kStripes), [&](const cv::Range& range) {
    for (int s = range.start; s < range.end; ++s) {
      Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();
      for (int y = rows * s / kStripes; y < rows * (s + 1) / kStripes; ++y) {
        const cv::Vec3f* v = level.vertices.ptr<cv::Vec3f>(y);
        const cv::Vec3f* n = level.normals.ptr<cv::Vec3f>(y);
        for (int x = 0; x < level.vertices.cols; ++x) {
          if (std::isnan(n[x][0])) continue;
          const Eigen::Vector3d p(v[x][0], v[x][1], v[x][2]), nn(n[x][0], n[x][1], n[x][2]);
          Eigen::Matrix<double, 6, 1> j;
          j << p.cross(nn), nn;
          P.noalias() += j * j.transpose();
        }
      }
      parts[s] = P;
    }
  });
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Eigen::Matrix<double, 6, 6>& P : parts) A += P;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A, Eigen::EigenvaluesOnly);
  const double max_ev = eig.eigenvalues()[5];
  if (!(max_ev > 0.0)) {
    *condition = 0.0;
    return 6;
  }
  *condition = eig.eigenvalues()[0] / max_ev;
  int degenerate = 0;
  for (int e = 0; e < 6; ++e) degenerate += eig.eigenvalues()[e] < degenerate_ratio * max_ev;
  return degenerate;
}

void ModelPyramid::build(cv::Mat* vertices_world, cv::Mat* normals_world, const PinholeCamera& camera,
                         const Eigen::Isometry3d& pose, int first_level, double max_range_m) {
  T_world_camera = pose;
  packed_unit_m = static_cast<float>(std::max(max_range_m, 1e-3) / 32767.0);
  const Eigen::Vector3f centre = pose.translation().cast<float>();
  levels[first_level].camera = camera;
  std::swap(levels[first_level].vertices, *vertices_world);
  std::swap(levels[first_level].normals, *normals_world);
  // Finer levels than the ray cast share its maps (headers only): ICP projects into whatever size it gets.
  for (int i = 0; i < first_level; ++i) levels[i] = levels[first_level];
  interleave(levels[first_level], centre, packed_unit_m, &packed[first_level]);
  for (int i = 0; i < first_level; ++i) packed[i] = packed[first_level];
  for (int i = first_level + 1; i < kPyramidLevels; ++i) {
    levels[i].camera = levels[i - 1].camera.scaled(0.5);
    downsampleVertexMap(levels[i - 1].vertices, &levels[i].vertices);
    downsampleVertexMap(levels[i - 1].normals, &levels[i].normals);
    cv::Mat& normals = levels[i].normals;
    cv::parallel_for_(cv::Range(0, normals.rows), [&normals](const cv::Range& band) {
      for (int y = band.start; y < band.end; ++y) {
        cv::Vec3f* n = normals.ptr<cv::Vec3f>(y);
        for (int x = 0; x < normals.cols; ++x) {
          const float len = std::sqrt(n[x].dot(n[x]));  // NaN stays NaN
          if (len > 1e-6f) n[x] *= 1.0f / len;
        }
      }
    });
    interleave(levels[i], centre, packed_unit_m, &packed[i]);
  }
}

Eigen::Matrix<double, 6, 6> covarianceFromInformation(const Eigen::Matrix<double, 6, 6>& ata, double rms_m,
                                                      double degenerate_ratio) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(ata);
  const double max_ev = eig.eigenvalues()[5];
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  for (int e = 0; e < 6; ++e) {
    const double ev = eig.eigenvalues()[e];
    const bool constrained = max_ev > 0.0 && ev >= degenerate_ratio * max_ev && ev > 0.0;
    const double variance = constrained ? std::min(kUnconstrainedVariance, rms_m * rms_m / ev) : kUnconstrainedVariance;
    cov += variance * eig.eigenvectors().col(e) * eig.eigenvectors().col(e).transpose();
  }
  return cov;
}

IcpResult ProjectiveIcp::align(const DepthPyramid& current, const ModelPyramid& model,
                               const Eigen::Isometry3d& initial_T_world_camera) const {
  IcpResult result;
  result.T_world_camera = initial_T_world_camera;
  // The pixel step of each level (icp_fine_stride, icp_mid_stride, 1).
  const std::array<int, kPyramidLevels> strides = icpStrides(config_);
  result.valid = current.validCount() / (strides[0] * strides[0]);  // comparable with the inliers counted below
  result.solved = true;
  const Eigen::Isometry3f T_mw = model.T_world_camera.inverse().cast<float>();
  const float dist_gate = static_cast<float>(config_.icp_distance_gate_m);
  const float cos_gate = static_cast<float>(std::cos(config_.icp_angle_gate_deg * M_PI / 180.0));
  Eigen::Isometry3d T = initial_T_world_camera;
  // The pyramid's packed levels; a level again only if it was built for another grid.
  const std::array<SampleGrid, kPyramidLevels> grids = icpSampleGrids(config_);
  std::array<const PackedSurface*, kPyramidLevels> packed;
  std::array<PackedSurface, kPyramidLevels> repacked;
  for (int level = 0; level < kPyramidLevels; ++level) {
    packed[level] = &current.packed(level);
    if (!(packed[level]->grid == grids[level])) {
      packSurface(current.level(level), grids[level], &repacked[level]);
      packed[level] = &repacked[level];
    }
  }
  for (int level = kPyramidLevels - 1; level >= 0; --level) {
    // Levenberg-Marquardt at the coarsest level (FusionConfig::icp_coarse_damping says why), a fraction of
    // the largest eigenvalue that shrinks each iteration.
    double damping = level == kPyramidLevels - 1 ? config_.icp_coarse_damping : 0.0;
    const double converged =
        level == 0 ? config_.icp_fine_convergence : config_.icp_convergence * static_cast<double>(1 << level);
    LimitCycleWatch cycles(converged);
    for (int it = 0; it < config_.icp_iterations[level]; ++it, damping *= config_.icp_coarse_damping_decay) {
      const Accumulator acc = accumulate(*packed[level], model, level, T.cast<float>(), T_mw, dist_gate, cos_gate,
                                         config_.icp_noise_floor_m, config_.depth_noise_k);
      Eigen::Matrix<double, 6, 6> A;
      Eigen::Matrix<double, 6, 1> b;
      int k = 0;
      for (int a = 0; a < 6; ++a)
        for (int c = a; c < 6; ++c) A(a, c) = A(c, a) = acc.ata[k++];
      for (int a = 0; a < 6; ++a) b[a] = acc.atb[a];
      if (acc.count < 6) {
        result.solved = false;
        break;
      }
      // Solution remapping (Zhang, Kaess and Singh, ICRA 2016): directions the depth barely constrains
      // (a corridor's axis, the length of a stair's edge) take no update, so they stay at the initial
      // guess (the IMU-rotated or held pose) instead of sliding on noise.
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A);
      const double max_ev = eig.eigenvalues()[5];
      if (!(max_ev > 0.0) || !eig.eigenvectors().allFinite()) {
        result.solved = false;
        break;
      }
      Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
      int degenerate = 0;
      for (int e = 0; e < 6; ++e) {
        const double ev = eig.eigenvalues()[e];
        if (ev < config_.icp_degenerate_ratio * max_ev) {
          ++degenerate;
          continue;
        }
        const Eigen::Matrix<double, 6, 1> v = eig.eigenvectors().col(e);
        x -= v * (v.dot(b) / (ev + damping * max_ev));
      }
      if (level == 0) {
        result.condition = eig.eigenvalues()[0] / max_ev;
        result.degenerate_directions = degenerate;
      }
      const bool cycle = cycles.settle(&x);
      const Eigen::Vector3d w = x.head<3>();
      const double angle = w.norm();
      Eigen::Isometry3d inc = Eigen::Isometry3d::Identity();
      if (angle > 1e-12) inc.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
      const Eigen::Vector3d c = T.translation();
      inc.translation() = c + x.tail<3>() - inc.linear() * c;
      T = inc * T;
      ++result.iterations;
      ++result.level_iterations[level];
      // Converged: the increment is below icp_fine_convergence (rad and m) at the finest level, and
      // 2^level icp_convergence above (FusionConfig says why): a coarse level only has to bring the next
      // one within its reach, and its last iterations on noisy depth were 0.01 mm steps back and forth (11
      // of at most 20 iterations at the coarsest level on the synthetic stairs' stereo depth). 4x per level
      // did as well with the gyro's guess but lost the basin without it (test_fusion_strided's stride 3
      // without a gyro: 16 mm, not 0.6, before the coarse level was damped).
      if (cycle || (angle < converged && x.tail<3>().norm() < converged)) break;
    }
    if (!result.solved) break;
  }
  // The finest level's statistics describe the pose returned: recompute them there.
  if (result.solved) {
    // Inliers: the pairs whose residual agrees with the depth's noise model (within agreement_sigmas), so
    // that noisier depth (stereo's at 2-3 m, a real camera's) is not judged by the clean depth's gates.
    const Accumulator acc = accumulate(*packed[0], model, 0, T.cast<float>(), T_mw, dist_gate, cos_gate,
                                       config_.icp_noise_floor_m, config_.depth_noise_k, config_.icp_agreement_sigmas);
    result.inliers = acc.count;
    result.overlap = acc.overlap;
    result.rms_m = acc.count ? std::sqrt(acc.r2 / acc.count) : 0.0;
    Eigen::Matrix<double, 6, 6> A;
    int k = 0;
    for (int a = 0; a < 6; ++a)
      for (int c = a; c < 6; ++c) A(a, c) = A(c, a) = acc.ata[k++];
    if (acc.count > 6) result.covariance = covarianceFromInformation(A, result.rms_m, config_.icp_degenerate_ratio);
  }
  result.T_world_camera = T;
  return result;
}

}  // namespace stm
