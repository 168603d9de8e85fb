#pragma once
// The robot's estimate of the table's pose, from camera frames: surfel tracking from the
// last estimate (or from the map prior at the start), SIFT global registration while there
// is no estimate or after it was lost, and a gate against jumps of a table that stands on
// the floor. Each frame is placed where the robot was at its exposure: the camera delivers
// it with a latency during which the robot moves on, so the estimator keeps a short history
// of base and camera poses.
//
// Frames: odom (wheel odometry), base_link, camera (optical), table (the model's frame).

#include <array>
#include <memory>
#include <optional>

#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "core/perception/global_registration.hpp"
#include "core/perception/object_model.hpp"
#include "core/perception/surfel_tracker.hpp"

namespace cocarry {

struct TableEstimatorParams {
  SurfelTrackerParams tracker;
  // Finds the table without a pose guess: at the start, and while tracking is lost. A
  // 160x120 frame of the held table has some 50-80 keypoints, so fewer inliers are
  // required than by default; the guess gates every solution and the tracker confirms it.
  GlobalRegistrationParams global_registration{.min_inliers = 6};
  // A global registration is taken only this close to the pose guess (the map prior, or
  // the last estimate) [m]; of a pose and its half turn about the table's vertical axis (a
  // rectangular table looks alike from both ends) the one nearer the guess's heading.
  double global_max_offset_m = 1.0;
  int lost_frames = 5;  // consecutive frames without a pose before the estimate counts as lost
  // A standing table does not move by itself: a tracked pose of a standing table this far
  // [m] from the last estimate in the odometry frame, from one frame to the next, is a
  // tracking error (a person walking by behind it can pull the tracker along in steps of
  // several centimetres); the frame is skipped and the estimate kept, unless this many
  // frames in a row jump (the table was moved after all, or the estimate was off).
  double standing_max_jump_m = 0.05;
  int standing_jump_frames = 20;
  // After a loss, this many frames (with features in view; at 20 Hz about 1 s) go to
  // global registration alone before the old estimate is tracked from as well.
  int relocalize_global_frames = 20;
};

// What the task knows of the table's motion: standing on the floor it stays put in the
// odometry frame; held by the robot it moves with the base.
enum class TableMotion { standing, held };

// Where the robot holds the table: the midpoint of its grasp points in the table frame and
// of its hands in the base frame [m] (joint encoders and the robot model). Along the
// table's length the camera, looking down that axis at the top's plane with the partner's
// arms over the far edge, constrains a held table poorly: with some partners the tracker
// settles 0.1-0.3 m off along it (bench figures in the README). The grip holds the
// table's end where the hands are, so a held table's position comes from the hands and
// its orientation (pitch above all: lift and lowering) from the camera.
struct GraspAnchor {
  Eigen::Vector3d grasp_mid_table = Eigen::Vector3d::Zero();
  Eigen::Vector3d hands_mid_base = Eigen::Vector3d::Zero();
};

struct TableEstimate {
  bool valid = false;  // a pose has been taken at least once
  bool lost = false;   // the last `lost_frames` frames gave no pose
  Eigen::Isometry3d T_odom_table = Eigen::Isometry3d::Identity();
  // In the base frame at the exposure of the last frame taken.
  Eigen::Isometry3d T_base_table = Eigen::Isometry3d::Identity();
  // Held tables: how far the tracked grasp midpoint was from the hands' in the last frame
  // taken [m] (what the anchor corrected); 0 otherwise.
  double anchor_offset_m = 0;
  int lost_frames = 0;           // consecutive frames without a pose
  int global_attempts = 0;       // frames given to global registration
  int global_registrations = 0;  // ... whose pose the tracker confirmed and that were taken
};

class TableEstimator {
 public:
  // The model must outlive the estimator (its surfel map finalised; global registration is
  // off when it has fewer features than global_registration.min_inliers). Until the first
  // frame is taken, the estimate is the prior (not valid).
  TableEstimator(const ObjectModel& model, const Eigen::Isometry3d& T_odom_table_prior,
                 const TableEstimatorParams& params = {});
  ~TableEstimator();
  TableEstimator(const TableEstimator&) = delete;
  TableEstimator& operator=(const TableEstimator&) = delete;

  // Where the base (odometry) and the camera (base frame) are at device time t_s; call once
  // per control cycle, before update().
  void remember_pose(double t_s, const Eigen::Isometry3d& T_odom_base,
                     const Eigen::Isometry3d& T_base_camera);

  // Registers a frame. Returns whether its pose was taken into the estimate; last_track()
  // holds the registration either way. `anchor` (held tables only): where the hands hold it.
  [[nodiscard]] bool update(const RgbdFrame& frame, TableMotion motion,
                            const std::optional<GraspAnchor>& anchor = std::nullopt);

  const TableEstimate& estimate() const { return estimate_; }
  const SurfelTrackResult& last_track() const { return last_track_; }
  const SurfelTracker& tracker() const { return tracker_; }

 private:
  struct StampedPose {
    double t_s = -1;
    Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  };
  const StampedPose& pose_at(double t_s) const;
  std::optional<SurfelTrackResult> register_globally(const RgbdFrame& frame,
                                                     const Eigen::Isometry3d& T_camera_guess,
                                                     const Eigen::Isometry3d& T_base_camera, bool& featured);

  TableEstimatorParams params_;
  SurfelTracker tracker_;
  std::unique_ptr<GlobalRegistration> registration_;  // null: the model has no features
  // 32 control cycles span 0.3 s at 100 Hz, more than a frame's latency.
  std::array<StampedPose, 32> pose_history_;
  std::size_t pose_history_next_ = 0;
  TableEstimate estimate_;
  SurfelTrackResult last_track_;
  int global_frames_lost_ = 0;  // frames given to global registration alone since the loss
  int jump_frames_ = 0;         // consecutive frames whose standing table jumped
};

}  // namespace cocarry
