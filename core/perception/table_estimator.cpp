#include "core/perception/table_estimator.hpp"

#include <cmath>
#include <numbers>

#include "core/kinematics/planar.hpp"

namespace cocarry {
namespace {

std::unique_ptr<GlobalRegistration> make_registration(const ObjectModel& model,
                                                      const GlobalRegistrationParams& params) {
  if (static_cast<int>(model.features.size()) < params.min_inliers) return nullptr;
  return std::make_unique<GlobalRegistration>(model, params);
}

}  // namespace

TableEstimator::TableEstimator(const ObjectModel& model, const Eigen::Isometry3d& T_odom_table_prior,
                               const TableEstimatorParams& params)
    : params_(params),
      tracker_(model.map, params.tracker),
      registration_(make_registration(model, params.global_registration)) {
  estimate_.T_odom_table = T_odom_table_prior;
}

TableEstimator::~TableEstimator() = default;

void TableEstimator::remember_pose(double t_s, const Eigen::Isometry3d& T_odom_base,
                                   const Eigen::Isometry3d& T_base_camera) {
  StampedPose& p = pose_history_[pose_history_next_];
  pose_history_next_ = (pose_history_next_ + 1) % pose_history_.size();
  p.t_s = t_s;
  p.T_odom_base = T_odom_base;
  p.T_base_camera = T_base_camera;
}

// The latest remembered pose at or before t_s, else the oldest one kept. Precondition:
// remember_pose() ran at least once.
const TableEstimator::StampedPose& TableEstimator::pose_at(double t_s) const {
  const StampedPose* best = nullptr;
  const StampedPose* oldest = nullptr;
  for (const StampedPose& p : pose_history_) {
    if (p.t_s < 0) continue;
    if (!oldest || p.t_s < oldest->t_s) oldest = &p;
    if (p.t_s <= t_s + 1e-6 && (!best || p.t_s > best->t_s)) best = &p;
  }
  return best ? *best : *oldest;
}

// Global registration of the frame, taken only near the guess (camera frame); nullopt when
// it finds nothing there or the tracker does not confirm it. `featured`: whether the frame
// had enough keypoints to decide (a covered lens has none).
std::optional<SurfelTrackResult> TableEstimator::register_globally(const RgbdFrame& frame,
                                                                   const Eigen::Isometry3d& T_camera_guess,
                                                                   const Eigen::Isometry3d& T_base_camera,
                                                                   bool& featured) {
  ++estimate_.global_attempts;
  const GlobalRegistrationResult g = registration_->register_frame(frame);
  featured = g.keypoints >= params_.global_registration.min_inliers;
  if (!g.success) return std::nullopt;
  const Eigen::Isometry3d T_base_guess = T_base_camera * T_camera_guess;
  Eigen::Isometry3d T_base_found = T_base_camera * g.T_camera_object;
  if (std::abs(wrap_angle(yaw_of(T_base_found) - yaw_of(T_base_guess))) > 0.5 * std::numbers::pi)
    T_base_found = T_base_found * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ());
  if ((T_base_found.translation() - T_base_guess.translation()).head<2>().norm() >
      params_.global_max_offset_m)
    return std::nullopt;
  const SurfelTrackResult r = tracker_.track(frame, T_base_camera.inverse() * T_base_found);
  if (r.lost) return std::nullopt;
  ++estimate_.global_registrations;
  return r;
}

bool TableEstimator::update(const RgbdFrame& frame, TableMotion motion,
                            const std::optional<GraspAnchor>& anchor) {
  TableEstimate& e = estimate_;
  const StampedPose& exposure = pose_at(frame.stamp_s);
  const Eigen::Isometry3d& T_base_cam = exposure.T_base_camera;
  const Eigen::Isometry3d& T_odom_base = exposure.T_odom_base;
  const bool held = motion == TableMotion::held;
  // A held table moves with the robot; a standing one stays put in the odometry frame.
  Eigen::Isometry3d T_base_table_guess =
      (e.valid && held) ? e.T_base_table : T_odom_base.inverse() * e.T_odom_table;
  if (e.valid && held && anchor)
    T_base_table_guess.translation() =
        anchor->hands_mid_base - T_base_table_guess.linear() * anchor->grasp_mid_table;
  const Eigen::Isometry3d T_camera_guess = T_base_cam.inverse() * T_base_table_guess;
  // Without a current estimate the table is searched for by global registration first.
  // At the start the prior is the fallback at once. After a loss the old estimate is
  // suspect (it was lost for a reason), so for a while only global registration may find
  // the table again; then tracking from the old estimate is tried as well.
  std::optional<SurfelTrackResult> found;
  const bool relocalizing = e.valid && e.lost;
  if (registration_ && (!e.valid || relocalizing)) {
    bool featured = false;
    found = register_globally(frame, T_camera_guess, T_base_cam, featured);
    if (relocalizing && featured) ++global_frames_lost_;
  }
  auto no_pose = [&] {
    ++e.lost_frames;
    e.lost = e.lost_frames >= params_.lost_frames;
    return false;
  };
  if (!found && relocalizing && registration_ && global_frames_lost_ <= params_.relocalize_global_frames) {
    last_track_ = SurfelTrackResult{};  // lost
    return no_pose();
  }
  last_track_ = found ? *found : tracker_.track(frame, T_camera_guess);
  if (last_track_.lost) return no_pose();
  const bool jumped =
      !found && !held && e.valid &&
      ((T_odom_base * T_base_cam * last_track_.T_camera_object).translation() - e.T_odom_table.translation())
              .norm() > params_.standing_max_jump_m;
  jump_frames_ = jumped ? jump_frames_ + 1 : 0;
  if (jumped && jump_frames_ < params_.standing_jump_frames) return false;
  jump_frames_ = 0;
  global_frames_lost_ = 0;
  e.lost_frames = 0;
  e.lost = false;
  e.valid = true;
  e.T_base_table = T_base_cam * last_track_.T_camera_object;
  e.anchor_offset_m = 0;
  if (held && anchor) {
    const Eigen::Vector3d anchored =
        anchor->hands_mid_base - e.T_base_table.linear() * anchor->grasp_mid_table;
    e.anchor_offset_m = (e.T_base_table.translation() - anchored).norm();
    e.T_base_table.translation() = anchored;
  }
  e.T_odom_table = T_odom_base * e.T_base_table;
  return true;
}

}  // namespace cocarry
