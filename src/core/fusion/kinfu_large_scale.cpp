#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "stereo_terrain_mapping/core/fusion/raycaster.h"

namespace stm {

namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

const char* toString(TrackingState state) {
  switch (state) {
    case TrackingState::kEmpty: return "empty";
    case TrackingState::kTracking: return "tracking";
    case TrackingState::kLost: return "lost";
  }
  return "unknown";
}

KinfuLargeScale::KinfuLargeScale(const FusionConfig& config, const PinholeCamera& camera,
                                 const Eigen::Isometry3d& T_world_camera0)
    : KinfuLargeScale(config, camera, T_world_camera0, nullptr) {}

KinfuLargeScale::KinfuLargeScale(const FusionConfig& config, const PinholeCamera& camera,
                                 const Eigen::Isometry3d& T_world_camera0, std::unique_ptr<TsdfVolume> volume)
    : config_(config), camera_(camera), icp_(config), T_world_camera_(T_world_camera0) {
  repairFusionConfig(&config_);
  icp_.setConfig(config_);
  const bool fits = volume && volume->resolution() == config_.volume_resolution &&
                    std::fabs(volume->sizeM() - config_.volume_size_m) < 1e-9 && volume->truncationM() == config_.truncation_m &&
                    volume->maxWeight() == TsdfVolume::clampedMaxWeight(config_.max_weight) &&
                    volume->allocatedBricks() == 0;
  volume_ = fits ? std::move(volume) : prepareVolume(config_);
  world_.reset(new WorldModel(config_.world_resolution_m));
  placeVolume(T_world_camera0);
  warmUp();
}

std::unique_ptr<TsdfVolume> KinfuLargeScale::prepareVolume(const FusionConfig& config) {
  FusionConfig c = config;
  repairFusionConfig(&c);
  auto volume = std::make_unique<TsdfVolume>(c.volume_resolution, c.volume_size_m, c.truncation_m, c.max_weight);
  const int64_t bricks = static_cast<int64_t>(volume->bricksPerSide()) * volume->bricksPerSide() * volume->bricksPerSide();
  volume->reserveBricks(static_cast<int>(std::min<int64_t>(kWarmBricks, bricks / 4)));
  return volume;
}

void KinfuLargeScale::warmUp() {
  // A map's first frame cost twice a later one (7-Scenes: 73-76 ms against 32-38, on the 2-core EPYC VM):
  // fresh memory for its bricks and the pyramid's images. Under overload that first frame is the gap to
  // the second, tracked from the gyro alone (no velocity yet): at 4x the replay's second frame came 0.67 s
  // of walking after the first and ICP settled 12 cm off. Here, at construction, it is out of the frame's
  // way; the bricks, most of it, are prepareVolume()'s, which a caller may run ahead of the first frame.
  pyramid_.build(cv::Mat::zeros(camera_.height, camera_.width, CV_32FC1), camera_, config_);
  const PinholeCamera ray_camera = pyramid_.level(config_.raycast_level).camera;
  ray_vertices_.create(ray_camera.height, ray_camera.width, CV_32FC3);
  ray_normals_.create(ray_camera.height, ray_camera.width, CV_32FC3);
}

void KinfuLargeScale::setConfig(const FusionConfig& config) {
  FusionConfig c = config;
  c.volume_size_m = config_.volume_size_m;
  c.volume_resolution = config_.volume_resolution;
  c.truncation_m = config_.truncation_m;
  c.world_resolution_m = config_.world_resolution_m;
  repairFusionConfig(&c);
  config_ = c;
  icp_.setConfig(config_);
}

Eigen::Vector3d KinfuLargeScale::targetPoint(const Eigen::Isometry3d& T) const {
  return T * Eigen::Vector3d(0.0, 0.0, config_.distance_camera_target_m);
}

void KinfuLargeScale::placeVolume(const Eigen::Isometry3d& T_world_camera) {
  volume_->reset(volume_->originCentredAt(targetPoint(T_world_camera)));
}

void KinfuLargeScale::exportVolumeToWorld() {
  volume_->forEachSurfaceVoxel(config_.world_min_weight,
                               [this](const Eigen::Vector3f& p, float, int) { world_->insertSurfacePoint(p); });
}

void KinfuLargeScale::reset(const Eigen::Isometry3d& T_world_camera) {
  exportVolumeToWorld();
  T_world_camera_ = T_world_camera;
  placeVolume(T_world_camera);
  model_ = ModelPyramid();
  state_ = TrackingState::kEmpty;
  lost_frames_ = 0;
  velocity_.clear();
  last_tracked_stamp_s_ = std::numeric_limits<double>::quiet_NaN();
  update_pending_ = false;
  skipped_updates_in_row_ = 0;
}

std::string KinfuLargeScale::plainFrame() const {
  // The frame's own geometry, at quarter resolution (0.3 ms): ICP's system about zero motion.
  double condition = 0.0;
  const int degenerate = countDegenerateDirections(pyramid_.level(2), config_.icp_degenerate_ratio, &condition);
  if (degenerate <= config_.max_degenerate_directions) return std::string();
  std::ostringstream why;
  why << "depth too plain to track: " << degenerate << " of 6 directions unconstrained by the frame's own "
      << "geometry (eigenvalue ratio " << condition << "), a textureless or planar view";
  return why.str();
}

std::string KinfuLargeScale::judge(const IcpResult& icp, const Eigen::Isometry3d& guess) const {
  std::ostringstream why;
  if (!icp.solved) {
    why << "ICP had no usable system (too few correspondences)";
  } else if (icp.overlap < config_.min_overlap_fraction * icp.valid) {
    why << "only " << icp.overlap << " of " << icp.valid << " valid pixels project onto the model, below "
        << config_.min_overlap_fraction * 100.0 << " %";
  } else if (icp.inliers < config_.min_inlier_fraction * icp.overlap) {
    // Pixels beyond the volume or the ray-cast model have nothing to pair with: they do not count against
    // the frame, only the pixels that do have a model surface to agree with.
    why << "ICP inliers " << icp.inliers << " of the " << icp.overlap << " pixels on the model (" << icp.valid
        << " valid), below " << config_.min_inlier_fraction * 100.0 << " %";
  } else if (icp.degenerate_directions > config_.max_degenerate_directions) {
    why << "ICP ill-conditioned: " << icp.degenerate_directions << " of 6 directions unconstrained by the depth "
        << "(smallest eigenvalue ratio " << icp.condition << "), a textureless or planar view";
  } else if (!icp.T_world_camera.matrix().allFinite()) {
    // NaN fails every comparison below and would pass as no jump at all, then place the volume at NaN.
    why << "ICP's pose is not finite";
  } else {
    const Eigen::Isometry3d step = guess.inverse() * icp.T_world_camera;
    const double t = step.translation().norm();
    const double r = Eigen::AngleAxisd(step.linear()).angle() * 180.0 / M_PI;
    // Per frame, or per the time since the last frame tracked at the robot's top speeds: after frames an
    // overloaded computer skipped (or a pause), the camera may truly have moved further than in one frame.
    const double gap_s = std::isfinite(gap_s_) && gap_s_ > 0.0 ? gap_s_ : 0.0;
    const double max_t = std::max(config_.max_translation_per_frame_m, config_.max_speed_mps * gap_s);
    const double max_r = std::max(config_.max_rotation_per_frame_deg, config_.max_turn_rate_dps * gap_s);
    if (t > max_t || r > max_r)
      why << "ICP jumped " << t << " m and " << r << " deg from the prediction, more than the motion allows ("
          << max_t << " m, " << max_r << " deg in " << gap_s << " s)";
  }
  return why.str();
}

void KinfuLargeScale::boundWorld() {
  if (!(config_.world_keep_radius_m > 0.0)) return;
  // A walk through the whole octree costs tens of ms once it holds a few 10 m of ground: prune only once
  // the volume has moved a quarter of the radius since the last pruning (the bound is then radius * 1.25).
  const Eigen::Vector3d centre = volume_->centre();
  if (pruned_at_valid_ && (centre - pruned_at_).norm() < 0.25 * config_.world_keep_radius_m) return;
  world_->keepWithin(centre.cast<float>(), config_.world_keep_radius_m);
  pruned_at_ = centre;
  pruned_at_valid_ = true;
}

double KinfuLargeScale::modelRange() const {
  // The model is packed in 16 bits at range / 32767 an axis (ModelPyramid::packed), so the range is the
  // least that holds every vertex. The ray cast ends at max_depth_m along the optical axis: twice that
  // along a ray covers fields of view up to 120 deg across the diagonal. And a vertex lies in the volume,
  // whose centre is within shift_threshold_m of the camera's target point: per axis at most half the
  // volume's size plus the target's distance and the threshold from the camera (the whole size is taken,
  // for margin). Defaults: min(7, 6) m, 0.18 mm a unit.
  return std::min(2.0 * config_.max_depth_m,
                  config_.volume_size_m + config_.distance_camera_target_m + config_.shift_threshold_m);
}

void KinfuLargeScale::integrateAndPredict(FusionFrameResult* result) {
  auto t0 = std::chrono::steady_clock::now();
  result->bricks_integrated = volume_->integrate(pyramid_.rawDepth(), camera_, T_world_camera_,
                                                 config_.integration_noise_sigmas * config_.depth_noise_k);
  const Eigen::Vector3d target = targetPoint(T_world_camera_);
  if ((target - volume_->centre()).norm() > config_.shift_threshold_m) {
    volume_->shiftTo(volume_->originCentredAt(target), config_.world_min_weight,
                     [this](const Eigen::Vector3f& p, float, int) { world_->insertSurfacePoint(p); });
    result->shifted = true;
    boundWorld();
  }
  result->timings.integrate_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  // The model at FusionConfig::raycast_level: 1 (the default) casts a quarter of full resolution's rays,
  // still denser than the finest level's stride-2 sampling needs.
  const int level = config_.raycast_level;
  const cv::Mat& hint = level == 0 ? pyramid_.rawDepth() : pyramid_.filteredDepth(level);
  result->raycast = raycastVolume(*volume_, pyramid_.level(level).camera, T_world_camera_, hint, config_.min_depth_m,
                                  config_.max_depth_m, &ray_vertices_, &ray_normals_);
  model_.build(&ray_vertices_, &ray_normals_, pyramid_.level(level).camera, T_world_camera_, level, modelRange());
  result->timings.raycast_ms = msSince(t0);
}

FusionFrameResult KinfuLargeScale::processFrame(const cv::Mat& depth_m, const Eigen::Quaterniond* rotation_prior) {
  MotionPrior prior;
  if (rotation_prior) {
    prior.has_rotation = true;
    prior.rotation = *rotation_prior;
  }
  return processFrame(depth_m, prior);
}

FusionFrameResult KinfuLargeScale::processFrame(const cv::Mat& depth_m, const MotionPrior& prior) {
  const auto start = std::chrono::steady_clock::now();
  FusionFrameResult result = track(depth_m, prior);
  updateModel(&result);
  result.timings.total_ms = msSince(start);
  return result;
}

FusionFrameResult KinfuLargeScale::track(const cv::Mat& depth_m, const MotionPrior& prior_in) {
  const auto start = std::chrono::steady_clock::now();
  FusionFrameResult result;
  CV_Assert(depth_m.type() == CV_32FC1 && depth_m.cols == camera_.width && depth_m.rows == camera_.height);
  pyramid_.build(depth_m, camera_, config_);
  result.timings.preprocess_ms = msSince(start);
  update_pending_ = false;

  gap_s_ = prior_in.stamp_s - last_tracked_stamp_s_;  // NaN without a stamp or a frame tracked before
  MotionPrior prior = prior_in;
  prior.has_rotation = prior.has_rotation && config_.use_imu_prior;
  prior.has_motion = prior.has_motion && config_.use_odom_prior;
  velocity_.setMaxGap(config_.constant_velocity_max_gap_s);
  const std::vector<PoseGuess> guesses =
      poseGuesses(T_world_camera_, prior, config_.use_constant_velocity ? &velocity_ : nullptr);
  // A lost frame holds the best-informed guess, so the next one starts closer.
  const Eigen::Isometry3d held = guesses.front().T_world_camera;

  const int64_t pixels = static_cast<int64_t>(camera_.width) * camera_.height;
  if (pyramid_.validCount() < config_.min_valid_fraction * pixels) {
    std::ostringstream why;
    why << "too few valid depth pixels: " << pyramid_.validCount() << " of " << pixels;
    result.failure = why.str();
  } else if (const std::string why = plainFrame(); !why.empty()) {
    // A bare wall or floor: whatever ICP returned for it would slide along the plane.
    result.failure = why;
  } else if (state_ == TrackingState::kEmpty) {
    T_world_camera_ = held;
    result.guess = guesses.front().source;
    result.tracked = true;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    size_t accepted = guesses.size();
    for (size_t i = 0; i < guesses.size(); ++i) {
      tryGuess(guesses[i], prior, &result);
      if (result.failure.empty()) {
        accepted = i;
        break;
      }
    }
    if (accepted < guesses.size()) crossCheck(guesses, accepted, prior, &result);
    result.timings.icp_ms = msSince(t0);
    result.tracked = result.failure.empty();
    if (result.tracked) T_world_camera_ = result.icp.T_world_camera;
  }

  if (result.tracked) {
    last_tracked_stamp_s_ = prior.stamp_s;
    velocity_.addPose(prior.stamp_s, T_world_camera_);
    update_pending_ = true;
  } else {
    markLost(&result, held);
  }
  result.state = state_;
  result.lost_frames = lost_frames_;
  result.T_world_camera = T_world_camera_;
  result.timings.total_ms = msSince(start);
  return result;
}

void KinfuLargeScale::tryGuess(const PoseGuess& g, const MotionPrior& prior, FusionFrameResult* result) const {
  result->icp = icp_.align(pyramid_, model_, g.T_world_camera);
  ++result->guesses_tried;
  result->guess = g.source;
  result->used_imu_prior = g.source == std::string("gyro") ||
                           (prior.has_rotation && g.source == std::string("constant velocity"));
  result->failure = judge(result->icp, g.T_world_camera);
}

namespace {

// How well an ICP result explains the frame: the share of the pixels on the model that found a gated
// correspondence. A wrong basin (a stair edge matched to the next one) loses pairs along the edges.
double icpFit(const IcpResult& icp) { return icp.overlap > 0 ? static_cast<double>(icp.inliers) / icp.overlap : 0.0; }
constexpr double kClearlyBetterFit = 0.01;  // a point of that share

}  // namespace

void KinfuLargeScale::crossCheck(const std::vector<PoseGuess>& guesses, size_t accepted, const MotionPrior& prior,
                                 FusionFrameResult* result) const {
  // ICP from the first guess that passes can still settle in a wrong basin when the camera moved far since
  // the last frame taken (a skipped frame's motion is several centimetres): on the synthetic stairs at a
  // stride of 5, one frame in 24 slid 36 mm along the walking direction and passed every test. The robot's
  // predictions of the whole motion (odom, constant velocity) that were not tried yet and disagree with the
  // result by more than cross_check_m or cross_check_deg are tried as well, and the better fit is kept.
  if (!config_.cross_check_predictions) return;
  const Eigen::Isometry3d T_accepted = result->icp.T_world_camera;
  for (size_t i = accepted + 1; i < guesses.size(); ++i) {
    const PoseGuess& g = guesses[i];
    if (g.source != std::string("constant velocity") && g.source != std::string("odom")) continue;
    const Eigen::Isometry3d d = T_accepted.inverse() * g.T_world_camera;
    if (d.translation().norm() < config_.cross_check_m &&
        Eigen::AngleAxisd(d.linear()).angle() < config_.cross_check_deg * M_PI / 180.0)
      continue;
    FusionFrameResult alternative = *result;
    tryGuess(g, prior, &alternative);  // counts the ICP run in alternative.guesses_tried
    result->guesses_tried = alternative.guesses_tried;
    // Clearly better only: on a near tie (a slide along a stair's edge fits as well) the accepted result,
    // from the measured guess, stays. Over ~50k pixels a share moves by well under a point on noise.
    if (alternative.failure.empty() && icpFit(alternative.icp) > icpFit(result->icp) + kClearlyBetterFit)
      *result = alternative;
  }
}

void KinfuLargeScale::markLost(FusionFrameResult* result, const Eigen::Isometry3d& held) {
  T_world_camera_ = held;
  if (state_ == TrackingState::kEmpty) return;
  state_ = TrackingState::kLost;
  if (++lost_frames_ >= config_.lost_frames_before_reset) {
    reset(T_world_camera_);
    result->volume_reset = true;
  }
}

bool KinfuLargeScale::modelUpdateMaySkip() const {
  return update_pending_ && !model_.empty() && state_ == TrackingState::kTracking &&
         skipped_updates_in_row_ < config_.max_skipped_model_updates;
}

void KinfuLargeScale::skipModelUpdate() {
  if (!update_pending_) return;
  update_pending_ = false;
  ++skipped_updates_in_row_;
  lost_frames_ = 0;
}

void KinfuLargeScale::updateModel(FusionFrameResult* result) {
  if (!update_pending_) return;
  update_pending_ = false;
  const auto start = std::chrono::steady_clock::now();
  integrateAndPredict(result);
  result->model_updated = true;
  state_ = TrackingState::kTracking;
  lost_frames_ = 0;
  skipped_updates_in_row_ = 0;
  result->state = state_;
  result->lost_frames = 0;
  result->timings.total_ms += msSince(start);
}

}  // namespace stm
