#include "core/perception/surfel_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace cocarry {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// exp of a twist (v, w) on SE(3), applied on the left.
Eigen::Isometry3d se3_exp(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d v = xi.head<3>(), w = xi.tail<3>();
  const double theta = w.norm();
  Eigen::Matrix3d R, V;
  const Eigen::Matrix3d W = skew(w);
  if (theta < 1e-9) {
    R = Eigen::Matrix3d::Identity() + W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W;
  } else {
    R = Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
    const double t2 = theta * theta;
    V = Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / t2 * W +
        (theta - std::sin(theta)) / (t2 * theta) * W * W;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = V * v;
  return T;
}

}  // namespace

SurfelTracker::SurfelTracker(const SurfelMap& model, const SurfelTrackerParams& params)
    : model_(model), params_(params), scene_([&] {
        SurfelMapParams p = params.scene_map;
        p.compute_normals = false;
        return p;
      }()) {
  if (std::abs(model.params().min_resolution_m - params.scene_map.min_resolution_m) > 1e-12 ||
      model.params().num_levels != params.scene_map.num_levels)
    throw std::invalid_argument(
        "SurfelTracker: scene map resolution " + std::to_string(params.scene_map.min_resolution_m) + " m x " +
        std::to_string(params.scene_map.num_levels) + " levels differs from the model's " +
        std::to_string(model.params().min_resolution_m) + " m x " +
        std::to_string(model.params().num_levels));
  model_.bounds(model_min_m_, model_max_m_);
  node_candidates_.reserve(model_.nodes().size() + 1);
  for (const SurfelNode& node : model_.nodes()) {
    node_candidates_.push_back(static_cast<int>(candidates_.size()));
    for (const int t : node.surfels) {
      if (t < 0 || !model_.surfels()[t].valid) continue;
      const Surfel& sm = model_.surfels()[t];
      candidates_.push_back({sm.mean_m, sm.view_dir, sm.colour, t});
    }
  }
  node_candidates_.push_back(static_cast<int>(candidates_.size()));
}

SurfelTrackResult SurfelTracker::track(const RgbdFrame& frame,
                                       const Eigen::Isometry3d& T_camera_object_guess) {
  SurfelInsertOptions options;
  options.crop = true;
  options.pixel_stride = scene_pixel_stride(frame.intrinsics, T_camera_object_guess);
  options.T_box_map = T_camera_object_guess.inverse();
  options.box_min_m = model_min_m_ - Eigen::Vector3d::Constant(params_.crop_margin_m);
  options.box_max_m = model_max_m_ + Eigen::Vector3d::Constant(params_.crop_margin_m);
  scene_.clear();
  scene_.add_frame(frame, Eigen::Isometry3d::Identity(), options);
  scene_.finalize();
  return align(scene_, T_camera_object_guess);
}

int SurfelTracker::scene_pixel_stride(const CameraIntrinsics& K,
                                      const Eigen::Isometry3d& T_camera_object_guess) const {
  if (!(params_.min_pixels_per_voxel_edge > 0)) return 1;
  double nearest_m = 1e300;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? model_max_m_.x() : model_min_m_.x(),
                                 (c & 2) ? model_max_m_.y() : model_min_m_.y(),
                                 (c & 4) ? model_max_m_.z() : model_min_m_.z());
    nearest_m = std::min(nearest_m, (T_camera_object_guess * corner).z());
  }
  const double d = std::max(nearest_m, params_.scene_map.min_depth_m);
  // Pixels across the finest voxel at depth d.
  const double pixels = scene_.resolution_m(scene_.finest_level_for_depth(d)) * std::min(K.fx, K.fy) / d;
  int stride = 1;
  while (stride < 8 && pixels / (2 * stride) >= params_.min_pixels_per_voxel_edge) stride *= 2;
  return stride;
}

void SurfelTracker::associate(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera,
                              int min_level) {
  associations_.clear();
  node_flag_.assign(scene.nodes().size(), 0);
  const Eigen::Matrix3d R = T_object_camera.linear();
  const auto& scene_surfels = scene.surfels();
  for (int level = std::max(0, min_level); level < scene.num_levels(); ++level) {
    const double res = scene.resolution_m(level), inv_res = 1.0 / res;
    const double max_d2 = params_.search_radius_factor * params_.search_radius_factor * res * res;
    for (const int n : scene.level_nodes(level)) {
      const SurfelNode& node = scene.nodes()[n];
      if (node_flag_[n] == 0 || !params_.skip_associated_parents) {
        for (const int s : node.surfels) {
          if (s < 0) continue;
          const Surfel& ss = scene_surfels[s];
          if (!ss.valid) continue;
          const Eigen::Vector3d q = T_object_camera * ss.mean_m;
          const Eigen::Vector3d view = R * ss.view_dir;
          // The 2x2x2 voxels whose centres surround q contain the nearest model means.
          const Eigen::Vector3d g = q * inv_res - Eigen::Vector3d::Constant(0.5);
          const Eigen::Vector3i base(static_cast<int>(std::floor(g.x())), static_cast<int>(std::floor(g.y())),
                                     static_cast<int>(std::floor(g.z())));
          NodeCache& cache = node_cache_[s];
          if (cache.base != base) {
            cache.base = base;
            for (int c = 0; c < 8; ++c)
              cache.nodes[c] = model_.find_node(
                  level, Eigen::Vector3i(base + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1)));
          }
          int best = -1;
          double best_d2 = max_d2;
          for (const int m : cache.nodes) {
            if (m < 0) continue;
            for (int j = node_candidates_[m]; j < node_candidates_[m + 1]; ++j) {
              const Candidate& sm = candidates_[j];
              if (sm.view_dir.dot(view) < params_.min_view_dot) continue;
              if (std::abs(sm.colour[0] - ss.colour[0]) > params_.max_delta_l ||
                  std::abs(sm.colour[1] - ss.colour[1]) > params_.max_delta_alpha ||
                  std::abs(sm.colour[2] - ss.colour[2]) > params_.max_delta_beta)
                continue;
              const double d2 = (sm.mean_m - q).squaredNorm();
              if (d2 < best_d2) best_d2 = d2, best = sm.surfel;
            }
          }
          if (best >= 0) {
            associations_.push_back({s, best});
            node_flag_[n] = 1;
          }
        }
      }
      if (node_flag_[n] != 0 && node.parent >= 0) node_flag_[node.parent] = 2;
    }
  }
}

void SurfelTracker::compute_terms(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera) {
  const Eigen::Matrix3d R = T_object_camera.linear();
  terms_.resize(associations_.size());
  for (std::size_t i = 0; i < associations_.size(); ++i) {
    const Surfel& ss = scene.surfels()[associations_[i].scene];
    const Surfel& sm = model_.surfels()[associations_[i].model];
    MatchTerm& mt = terms_[i];
    Eigen::Matrix3d S = sm.cov_m2 + R * ss.cov_m2 * R.transpose();
    mt.target = sm.mean_m;
    mt.colour_m2 = 0;
    double colour_det = 1;
    if (params_.colour_in_likelihood) {
      // 6-D Mahalanobis distance split by the Schur complement: the position residual
      // conditioned on the colour residual, plus the (pose-independent) colour term.
      const Eigen::Matrix3d Scc =
          sm.colour_cov + ss.colour_cov + params_.colour_variance_floor * Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d Scc_inv = Scc.inverse();
      const Eigen::Vector3d colour_residual = sm.colour - ss.colour;
      const Eigen::Matrix3d Spc = sm.cross_cov + R * ss.cross_cov;
      const Eigen::Matrix3d K = Spc * Scc_inv;
      mt.target.noalias() -= K * colour_residual;
      S.noalias() -= K * Spc.transpose();
      mt.colour_m2 = colour_residual.dot(Scc_inv * colour_residual);
      colour_det = Scc.determinant();
    }
    const double det = S.determinant();
    mt.ok = det > 0;  // degenerate pairs cannot happen with the covariance floors
    if (!mt.ok) continue;
    mt.W = S.inverse();
    mt.det = det * colour_det;
  }
}

double SurfelTracker::accumulate(const SurfelMap& scene, const Eigen::Isometry3d& T_object_camera,
                                 bool with_derivatives, Eigen::Matrix<double, 6, 6>& H,
                                 Eigen::Matrix<double, 6, 1>& g, double* log_likelihood) {
  H.setZero();
  g.setZero();
  double cost = 0, ll = 0;
  const double k = params_.huber_mahalanobis;
  const double log_norm = (params_.colour_in_likelihood ? 6 : 3) * 0.9189385332046727;
  Eigen::Matrix3d H_tt = Eigen::Matrix3d::Zero(), H_tr = Eigen::Matrix3d::Zero(),
                  H_rr = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g_t = Eigen::Vector3d::Zero(), g_r = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < associations_.size(); ++i) {
    const MatchTerm& mt = terms_[i];
    if (!mt.ok) continue;
    const Eigen::Vector3d q = T_object_camera * scene.surfels()[associations_[i].scene].mean_m;
    const Eigen::Vector3d d = mt.target - q;
    const Eigen::Vector3d Wd = mt.W * d;
    const double m2 = d.dot(Wd) + mt.colour_m2;
    // Huber: quadratic up to k, linear beyond (weight k / m).
    double w = 1.0, c = 0.5 * m2;
    if (k > 0 && m2 > k * k) {
      const double m = std::sqrt(m2);
      w = k / m;
      c = k * m - 0.5 * k * k;
    }
    cost += c;
    if (log_likelihood) ll += -0.5 * m2 - 0.5 * std::log(mt.det) - log_norm;
    if (!with_derivatives) continue;
    // d(xi) = mu_m - exp(xi) q  =>  J = [-I, [q]x]; J^T W J and J^T W d by blocks
    // ([q]x^T = -[q]x).
    const Eigen::Matrix3d Q = skew(q);
    const Eigen::Matrix3d WQ = mt.W * Q;
    H_tt.noalias() += w * mt.W;
    H_tr.noalias() -= w * WQ;
    H_rr.noalias() -= w * (Q * WQ);
    g_t.noalias() -= w * Wd;
    g_r.noalias() -= w * (Q * Wd);
  }
  if (with_derivatives) {
    H.topLeftCorner<3, 3>() = H_tt;
    H.topRightCorner<3, 3>() = H_tr;
    H.bottomLeftCorner<3, 3>() = H_tr.transpose();
    H.bottomRightCorner<3, 3>() = H_rr;
    g.head<3>() = g_t;
    g.tail<3>() = g_r;
  }
  if (log_likelihood) *log_likelihood = ll;
  return cost;
}

SurfelTrackResult SurfelTracker::align(const SurfelMap& scene,
                                       const Eigen::Isometry3d& T_camera_object_guess) {
  SurfelTrackResult result;
  result.scene_surfels = scene.num_valid_surfels();
  const Eigen::Isometry3d T_guess = T_camera_object_guess.inverse();  // object <- camera
  constexpr int kNoKey = std::numeric_limits<int>::min();
  node_cache_.assign(scene.surfels().size(), NodeCache{Eigen::Vector3i::Constant(kNoKey), {}});
  Eigen::Isometry3d T = T_guess;
  Eigen::Matrix<double, 6, 6> H;
  Eigen::Matrix<double, 6, 1> g;
  double lambda = params_.lm_lambda_init;
  int iterations = 0;
  bool ok = true;
  const int total = params_.lm_iterations + params_.newton_iterations;
  // Re-associating is the costliest step; skip it while the pose has hardly moved since
  // the last association at the same level range (a tenth of the finest voxel).
  Eigen::Isometry3d T_associated = T;
  int associated_level = -1;
  const Eigen::Vector3d centre = 0.5 * (model_min_m_ + model_max_m_);
  // Levels finer than the scene's finest node hold nothing (at 1.3-2 m the finest voxels
  // are 5-10 cm, levels 2-3): associating from a finer level gives the same pairs, so the
  // coarse-to-fine schedule is complete once it reaches this level.
  int finest_level = 0;
  while (finest_level + 1 < scene.num_levels() && scene.level_nodes(finest_level).empty()) ++finest_level;
  const double reassociate_m = params_.reassociate_voxel_fraction * params_.scene_map.min_resolution_m;
  // Associations and their terms at the levels from min_level for the pose T.
  const auto update_associations = [&](int min_level) {
    min_level = std::max(min_level, finest_level);
    const Eigen::Isometry3d moved = T_associated.inverse() * T;
    if (associated_level != min_level || (moved * centre - centre).norm() > reassociate_m ||
        Eigen::AngleAxisd(moved.linear()).angle() * 1.0 /* m lever arm */ > reassociate_m) {
      associate(scene, T, min_level);
      compute_terms(scene, T);
      T_associated = T;
      associated_level = min_level;
    }
  };
  for (int it = 0; it < total && ok; ++it) {
    const bool newton = it >= params_.lm_iterations;
    update_associations(newton ? 0 : std::max(0, params_.coarse_start_level - it));
    if (static_cast<int>(associations_.size()) < 6) {
      ok = false;
      break;
    }
    const double cost = accumulate(scene, T, true, H, g, nullptr);
    Eigen::Matrix<double, 6, 1> step;
    bool accepted = false;
    for (int attempt = 0; attempt < 10 && !accepted; ++attempt) {
      Eigen::Matrix<double, 6, 6> A = H;
      if (!newton) A.diagonal() += lambda * H.diagonal();
      step = -A.ldlt().solve(g);
      if (!step.allFinite()) {
        ok = false;
        break;
      }
      const Eigen::Isometry3d T_new = se3_exp(step) * T;
      if (newton) {
        T = T_new;
        accepted = true;
        break;
      }
      Eigen::Matrix<double, 6, 6> Hd;
      Eigen::Matrix<double, 6, 1> gd;
      const double new_cost = accumulate(scene, T_new, false, Hd, gd, nullptr);
      if (new_cost <= cost) {
        T = T_new;
        lambda = std::max(lambda * 0.1, 1e-9);
        accepted = true;
      } else {
        lambda *= 10;
      }
    }
    ++iterations;
    const bool small = step.head<3>().norm() + step.tail<3>().norm() < params_.convergence_step;
    if (newton) {
      if (small) break;
    } else if ((!accepted || small) && params_.coarse_start_level - it <= finest_level) {
      it = params_.lm_iterations - 1;  // LM converged: continue with the Newton steps
    }
  }
  // The result's associations, likelihood and covariance at the final pose (all levels).
  update_associations(0);
  double ll = 0;
  accumulate(scene, T, true, H, g, &ll);
  result.iterations = iterations;
  result.matched_surfels = static_cast<int>(associations_.size());
  result.log_likelihood = ll;
  result.T_camera_object = T.inverse();
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(H);
  if (lu.isInvertible()) result.covariance = lu.inverse();
  const double jump_m = (T_camera_object_guess * centre - result.T_camera_object * centre).norm();
  const double jump_rad = Eigen::AngleAxisd(T_guess.linear() * T.linear().transpose()).angle();
  result.lost = !ok || result.matched_surfels < params_.min_matches || jump_m > params_.max_jump_m ||
                jump_rad > params_.max_jump_rad || !result.T_camera_object.matrix().allFinite();
  return result;
}

}  // namespace cocarry
