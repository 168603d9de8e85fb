#pragma once
// Real-time object tracking by registering a scene surfel map to a model surfel map
// (Stückler & Behnke, section V.B.3).
//
// Per frame: a scene map of the points inside the model's bounding box (plus a margin)
// around the predicted pose (optionally every n-th pixel, min_pixels_per_voxel_edge);
// associations from scene surfels to model surfels by octree
// look-ups at each scene surfel's own resolution, finest first (a scene node is skipped
// when one of its descendants is already associated), gated by view direction and
// colour; the pose maximising the matching likelihood of eq. (4)-(5),
//   prod N(mu_m - T mu_s; 0, Sigma_m + R Sigma_s R^T)   (position part of the surfels),
// by Levenberg-Marquardt and then undamped Gauss-Newton ("Newton") steps on SE(3).
// Associations and their covariances are re-evaluated when the pose has moved by more
// than a tenth of the finest voxel (or 1.25 mrad) since the last association
// (reassociate_voxel_fraction).
// There is no pose prior: in particular pitch is not damped (it carries the lift signal).
//
// Not thread-safe; one tracker per camera. The scene map and association buffers are
// reused frame to frame.

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/devices/devices.hpp"
#include "core/perception/surfel_map.hpp"

namespace cocarry {

struct SurfelTrackerParams {
  // Scene map: min_resolution_m and num_levels must equal the model's; its normals are
  // never computed (compute_normals is ignored: association needs none). Surfels count
  // from 3 points (not the authors' 10): at 160x120 most 5 cm voxels hold fewer than 10
  // points, and the extra fine associations halve the yaw error on rendered frames
  // (the covariance floor keeps such surfels' covariances invertible).
  SurfelMapParams scene_map = [] {
    SurfelMapParams p;
    p.min_points = 3;
    return p;
  }();
  int lm_iterations = 20;     // at most, Levenberg-Marquardt
  int newton_iterations = 5;  // at most, undamped steps afterwards
  double lm_lambda_init = 1e-4;
  // Re-associate (and re-evaluate the match covariances) once the pose has moved by more
  // than this fraction of the finest voxel edge (model centre displacement, or rotation
  // times 1 m) since the last association.
  double reassociate_voxel_fraction = 0.1;
  double convergence_step = 1e-6;  // stop when |translation step| [m] + |rotation step| [rad] is below
  double crop_margin_m = 0.15;     // scene points kept within the model's box grown by this
  // Scene map pixel stride (0 = every pixel, the default): the largest power of two, at
  // most 8, such that a finest voxel at the nearest depth of the model's box around the
  // guess still spans this many used pixels along each image axis. One stride for the
  // whole frame keeps every surfel's points an unweighted sample (a per-pixel stride
  // would reweight voxels across depth edges). With 4: 1 at 160x120, 2 at 640x480 and
  // 1 m, 4 at 1.5 m; bench_tracking at 640x480 is then 2.5x faster but its errors grow by
  // 10-30 % (0.1-0.3 mm, 0.02-0.05 deg), and fewer single-frame refinements after
  // global registration reach 5 mm / 0.5 deg (9 of 20 instead of 13), so it is off.
  double min_pixels_per_voxel_edge = 0.0;
  // Eq. (5) over the full 6-D surfels (the paper's joint shape-colour distribution):
  // the colour difference, through the position-colour covariance, shifts where a
  // surfel's position is expected (texture edges constrain in-plane motion). The pose
  // acts on the spatial part only. false = position part only.
  bool colour_in_likelihood = true;
  double colour_variance_floor = 1e-5;  // added to the colour covariance (L-alpha-beta units^2)
  double search_radius_factor = 2.0;    // association radius in voxel edges (authors: 2)
  double min_view_dot = 0.5;            // association gate on view directions (cosine)
  double max_delta_l = 0.5;             // association gates on colour (L-alpha-beta)
  double max_delta_alpha = 0.1;
  double max_delta_beta = 0.1;
  // Associations whose Mahalanobis distance exceeds this get a Huber weight (robust to
  // occluders and mixed surfels); <= 0 disables.
  double huber_mahalanobis = 3.0;
  // Coarse-to-fine as the authors: skip a scene node when a finer one below it is
  // associated. false associates every level (more constraints, slower).
  bool skip_associated_parents = true;
  // Widens the basin of convergence: LM iteration i associates only scene levels
  // >= coarse_start_level - i (finer levels join one per iteration; levels finer than the
  // scene's finest node are empty, so the schedule ends there). 0 = all levels from the
  // start.
  int coarse_start_level = 3;
  int min_matches = 20;     // fewer associations -> lost
  double max_jump_m = 0.3;  // model centre moved farther than this from the guess -> lost
  double max_jump_rad = 0.5;
};

struct SurfelTrackResult {
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  // Covariance of the pose: inverse Gauss-Newton Hessian of the negative
  // log-likelihood, for a left perturbation (translation m, rotation rad) of
  // T_object_camera expressed in the object frame.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  int iterations = 0;
  int matched_surfels = 0;
  int scene_surfels = 0;      // valid scene surfels (all levels)
  double log_likelihood = 0;  // of the final associations, eq. (4)
  bool lost = true;
};

// Object pose in the current camera frame predicted from the previous estimate and the
// camera motion between the frames (odometry plus kinematics): T_prev_current maps
// points from the current camera frame into the previous one.
inline Eigen::Isometry3d predict_object_pose(const Eigen::Isometry3d& T_camera_object_previous,
                                             const Eigen::Isometry3d& T_prev_current) {
  return T_prev_current.inverse() * T_camera_object_previous;
}

class SurfelTracker {
 public:
  // The model must outlive the tracker and be finalised. Throws std::invalid_argument
  // when the scene and model resolutions differ.
  SurfelTracker(const SurfelMap& model, const SurfelTrackerParams& params = {});

  // Builds the scene map from the frame and registers it, starting at the guess.
  SurfelTrackResult track(const RgbdFrame& frame, const Eigen::Isometry3d& T_camera_object_guess);

  // Registers an already finalised scene map (camera frame) to the model.
  SurfelTrackResult align(const SurfelMap& scene, const Eigen::Isometry3d& T_camera_object_guess);

  // The scene map's pixel stride for a frame from a camera with intrinsics K
  // (min_pixels_per_voxel_edge).
  int scene_pixel_stride(const CameraIntrinsics& K, const Eigen::Isometry3d& T_camera_object_guess) const;

  const SurfelMap& scene_map() const { return scene_; }
  const SurfelTrackerParams& params() const { return params_; }

  struct Association {
    int scene = -1;  // surfel indices
    int model = -1;
  };
  // Associations of the last align() (for visualisation).
  const std::vector<Association>& associations() const { return associations_; }

 private:
  // An association's matching term, evaluated when associating (pose T_a): the
  // covariance Sigma_m + R_a Sigma_s R_a^T conditioned on the colour residual and its
  // inverse. Between re-associations the rotation moves by less than
  // reassociate_rad, so only the residual is re-evaluated per iteration.
  struct MatchTerm {
    Eigen::Matrix3d W = Eigen::Matrix3d::Zero();       // inverse conditioned position covariance
    Eigen::Vector3d target = Eigen::Vector3d::Zero();  // mu_m minus the colour-conditioned shift
    double colour_m2 = 0;                              // pose-independent colour Mahalanobis distance^2
    double det = 1;   // of the 6-D (or 3-D) covariance (its log only for the result)
    bool ok = false;  // false for a degenerate covariance (skipped)
  };

  void associate(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera, int min_level);
  void compute_terms(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera);
  // Normal equations of the current associations at T; returns the robust cost (sum of
  // 0.5 d^T W d, Huber beyond huber_mahalanobis) without the log-determinant terms.
  double accumulate(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera, bool with_derivatives,
                    Eigen::Matrix<double, 6, 6>& H, Eigen::Matrix<double, 6, 1>& g, double* log_likelihood);

  const SurfelMap& model_;
  SurfelTrackerParams params_;
  SurfelMap scene_;
  Eigen::Vector3d model_min_m_, model_max_m_;
  std::vector<Association> associations_;
  std::vector<MatchTerm> terms_;  // parallel to associations_
  // The model's valid surfels, compact and grouped by node, for the association loop:
  // node n's are candidates_[node_candidates_[n] .. node_candidates_[n + 1]).
  struct Candidate {
    Eigen::Vector3d mean_m, view_dir, colour;
    int surfel;
  };
  std::vector<Candidate> candidates_;
  std::vector<int> node_candidates_;
  // Per scene surfel: the model nodes of the 2x2x2 voxels last looked up, while the pose
  // moves too little to change them (most iterations), no hash look-ups.
  struct NodeCache {
    Eigen::Vector3i base;
    std::array<int, 8> nodes;
  };
  std::vector<NodeCache> node_cache_;
  std::vector<unsigned char> node_flag_;  // per scene node: 1 associated, 2 descendant associated
};

}  // namespace cocarry
