#include "core/people/person_tracker.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry::people {
namespace {

void require(bool ok, const char* name, double value, const char* rule) {
  if (!ok)
    throw std::invalid_argument(std::string("PersonTrackerParams.") + name + ": must be " + rule + ", got " +
                                std::to_string(value));
}

// Ties broken by index so that the result never depends on the sort's stability.
template <class C>
bool cheaper_first(const C& a, const C& b) {
  if (a.cost != b.cost) return a.cost < b.cost;
  if (a.track != b.track) return a.track < b.track;
  return a.detection < b.detection;
}

Transform2 pose_of(const Odometry& o) {
  Transform2 T = Transform2::Identity();
  T.translate(Eigen::Vector2d(o.x_m, o.y_m));
  T.rotate(o.yaw_rad);
  return T;
}

}  // namespace

PersonTracker::PersonTracker(const PersonTrackerParams& p) : params_(p) {
  require(p.max_leg_pair_distance_m > 0, "max_leg_pair_distance_m", p.max_leg_pair_distance_m, "> 0");
  require(p.accel_noise_m_s2 > 0, "accel_noise_m_s2", p.accel_noise_m_s2, "> 0");
  require(p.leg_pair_sigma_m > 0, "leg_pair_sigma_m", p.leg_pair_sigma_m, "> 0");
  require(p.single_leg_sigma_m > 0, "single_leg_sigma_m", p.single_leg_sigma_m, "> 0");
  require(p.trunk_sigma_m > 0, "trunk_sigma_m", p.trunk_sigma_m, "> 0");
  require(p.gate_chi2 > 0, "gate_chi2", p.gate_chi2, "> 0");
  require(p.max_leg_distance_m > 0, "max_leg_distance_m", p.max_leg_distance_m, "> 0");
  require(p.max_trunk_distance_m > 0, "max_trunk_distance_m", p.max_trunk_distance_m, "> 0");
  require(p.initial_position_sigma_m > 0, "initial_position_sigma_m", p.initial_position_sigma_m, "> 0");
  require(p.initial_velocity_sigma_m_s > 0, "initial_velocity_sigma_m_s", p.initial_velocity_sigma_m_s,
          "> 0");
  require(p.max_speed_m_s > 0, "max_speed_m_s", p.max_speed_m_s, "> 0");
  require(p.confirm_hits >= 1, "confirm_hits", p.confirm_hits, ">= 1");
  require(p.confirm_confidence >= 0 && p.confirm_confidence <= 1, "confirm_confidence", p.confirm_confidence,
          "in [0, 1]");
  require(p.initial_confidence >= 0 && p.initial_confidence <= 1, "initial_confidence", p.initial_confidence,
          "in [0, 1]");
  require(p.pair_gain > 0 && p.pair_gain <= 1, "pair_gain", p.pair_gain, "in (0, 1]");
  require(p.single_gain > 0 && p.single_gain <= 1, "single_gain", p.single_gain, "in (0, 1]");
  require(p.confidence_decay_s > 0, "confidence_decay_s", p.confidence_decay_s, "> 0");
  require(p.max_unseen_s > 0, "max_unseen_s", p.max_unseen_s, "> 0");
  require(p.max_unseen_legs_s > 0, "max_unseen_legs_s", p.max_unseen_legs_s, "> 0");
  require(p.max_unseen_legs_confirmed_s > 0, "max_unseen_legs_confirmed_s", p.max_unseen_legs_confirmed_s,
          "> 0");
  require(p.tentative_max_unseen_s > 0, "tentative_max_unseen_s", p.tentative_max_unseen_s, "> 0");
  require(p.max_occluded_s > 0, "max_occluded_s", p.max_occluded_s, "> 0");
  require(p.occlusion_margin_m >= 0, "occlusion_margin_m", p.occlusion_margin_m, ">= 0");
  require(p.occlusion_half_width_m > 0, "occlusion_half_width_m", p.occlusion_half_width_m, "> 0");
  require(p.occlusion_fraction > 0 && p.occlusion_fraction <= 1, "occlusion_fraction", p.occlusion_fraction,
          "in (0, 1]");
  require(p.merge_distance_m >= 0, "merge_distance_m", p.merge_distance_m, ">= 0");
  require(p.max_tracks >= 1, "max_tracks", p.max_tracks, ">= 1");
  require(p.max_detections >= 1, "max_detections", p.max_detections, ">= 1");

  const auto nt = static_cast<std::size_t>(p.max_tracks);
  const auto nd = static_cast<std::size_t>(p.max_detections);
  tracks_.reserve(nt + 1);
  track_leg_a_.reserve(nt + 1);
  track_leg_b_.reserve(nt + 1);
  track_updated_.reserve(nt + 1);
  for (auto* v : {&leg_detections_, &trunk_detections_}) v->reserve(nd);
  for (auto* v : {&legs_, &trunks_}) v->reserve(nd);
  for (auto* v : {&leg_used_, &trunk_used_}) v->reserve(nd);
  candidates_.reserve(nt * nd + nd * nd);
  base_ws_.segments.reserve(nd);
  chest_ws_.segments.reserve(nd);
}

void PersonTracker::reset() {
  tracks_.clear();
  next_id_ = 1;
  has_stamp_ = false;
}

void PersonTracker::reserve_output(PeopleOutput& out) const {
  out.tracks.reserve(static_cast<std::size_t>(params_.max_tracks) + 1);
  out.legs_odom_m.reserve(static_cast<std::size_t>(params_.max_detections));
  out.trunks_odom_m.reserve(static_cast<std::size_t>(params_.max_detections));
}

void PersonTracker::predict(double dt) {
  if (dt <= 0) return;
  Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
  F(0, 2) = F(1, 3) = dt;
  // Discrete white-noise acceleration model.
  const double q = params_.accel_noise_m_s2 * params_.accel_noise_m_s2;
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  const double q11 = q * dt * dt * dt / 3.0, q12 = q * dt * dt / 2.0, q22 = q * dt;
  Q(0, 0) = Q(1, 1) = q11;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = q12;
  Q(2, 2) = Q(3, 3) = q22;
  for (PersonTrack& t : tracks_) {
    t.position_m += dt * t.velocity_m_s;
    t.covariance = F * t.covariance * F.transpose() + Q;
  }
}

double PersonTracker::mahalanobis2(const PersonTrack& t, const Eigen::Vector2d& z, double sigma_m) const {
  const Eigen::Matrix2d S =
      t.covariance.topLeftCorner<2, 2>() + sigma_m * sigma_m * Eigen::Matrix2d::Identity();
  const Eigen::Vector2d v = z - t.position_m;
  return v.dot(S.inverse() * v);
}

void PersonTracker::kalman_update(PersonTrack& t, const Eigen::Vector2d& z, double sigma_m) const {
  const Eigen::Matrix2d S =
      t.covariance.topLeftCorner<2, 2>() + sigma_m * sigma_m * Eigen::Matrix2d::Identity();
  const Eigen::Matrix<double, 4, 2> K = t.covariance.leftCols<2>() * S.inverse();
  const Eigen::Vector2d v = z - t.position_m;
  Eigen::Vector4d x;
  x << t.position_m, t.velocity_m_s;
  x += K * v;
  t.position_m = x.head<2>();
  t.velocity_m_s = x.tail<2>();
  const double speed = t.velocity_m_s.norm();
  if (speed > params_.max_speed_m_s) t.velocity_m_s *= params_.max_speed_m_s / speed;
  Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
  H(0, 0) = H(1, 1) = 1;
  // Joseph form keeps the covariance symmetric positive definite.
  const Eigen::Matrix4d I_KH = Eigen::Matrix4d::Identity() - K * H;
  t.covariance = I_KH * t.covariance * I_KH.transpose() + sigma_m * sigma_m * K * K.transpose();
}

void PersonTracker::associate_trunks(double stamp_s) {
  candidates_.clear();
  const int nt = static_cast<int>(tracks_.size());
  const int nd = static_cast<int>(trunks_.size());
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < nd; ++j) {
      if ((trunks_[j] - tracks_[i].position_m).norm() > params_.max_trunk_distance_m) continue;
      const double d2 = mahalanobis2(tracks_[i], trunks_[j], params_.trunk_sigma_m);
      if (d2 <= params_.gate_chi2) candidates_.push_back({d2, i, j});
    }
  std::sort(candidates_.begin(), candidates_.end(), cheaper_first<Candidate>);
  for (const Candidate& c : candidates_) {
    PersonTrack& t = tracks_[c.track];
    if (trunk_used_[c.detection] || t.trunk_this_cycle) continue;
    trunk_used_[c.detection] = 1;
    t.trunk_this_cycle = true;
    kalman_update(t, trunks_[c.detection], params_.trunk_sigma_m);
    t.confidence += params_.pair_gain * (1 - t.confidence);
    t.last_seen_s = stamp_s;
    track_updated_[c.track] = 1;
  }
}

void PersonTracker::associate_legs(double stamp_s) {
  candidates_.clear();
  const int nt = static_cast<int>(tracks_.size());
  const int nd = static_cast<int>(legs_.size());
  for (int i = 0; i < nt; ++i) {
    track_leg_a_[i] = track_leg_b_[i] = -1;
    for (int j = 0; j < nd; ++j) {
      if ((legs_[j] - tracks_[i].position_m).norm() > params_.max_leg_distance_m) continue;
      const double d2 = mahalanobis2(tracks_[i], legs_[j], params_.single_leg_sigma_m);
      if (d2 <= params_.gate_chi2) candidates_.push_back({d2, i, j});
    }
  }
  std::sort(candidates_.begin(), candidates_.end(), cheaper_first<Candidate>);
  for (const Candidate& c : candidates_) {
    if (leg_used_[c.detection]) continue;
    int& a = track_leg_a_[c.track];
    int& b = track_leg_b_[c.track];
    if (a < 0) {
      a = c.detection;
    } else if (b < 0 && (legs_[a] - legs_[c.detection]).norm() <= params_.max_leg_pair_distance_m) {
      b = c.detection;
    } else {
      continue;
    }
    leg_used_[c.detection] = 1;
  }
  for (int i = 0; i < nt; ++i) {
    const int a = track_leg_a_[i], b = track_leg_b_[i];
    if (a < 0) continue;
    PersonTrack& t = tracks_[i];
    if (b >= 0) {
      kalman_update(t, 0.5 * (legs_[a] + legs_[b]), params_.leg_pair_sigma_m);
      t.confidence += params_.pair_gain * (1 - t.confidence);
      t.legs_this_cycle = 2;
    } else {
      kalman_update(t, legs_[a], params_.single_leg_sigma_m);
      t.confidence += params_.single_gain * (1 - t.confidence);
      t.legs_this_cycle = 1;
    }
    t.last_seen_s = t.last_leg_seen_s = stamp_s;
    track_updated_[i] = 1;
  }
}

void PersonTracker::start_track(const Eigen::Vector2d& position, double stamp_s) {
  if (static_cast<int>(tracks_.size()) >= params_.max_tracks) return;
  for (const PersonTrack& t : tracks_)
    if ((t.position_m - position).norm() < params_.new_track_min_separation_m) return;
  PersonTrack& t = tracks_.emplace_back();
  t.id = next_id_++;
  t.position_m = position;
  t.velocity_m_s.setZero();
  t.covariance.setZero();
  const double sp = params_.initial_position_sigma_m, sv = params_.initial_velocity_sigma_m_s;
  t.covariance(0, 0) = t.covariance(1, 1) = sp * sp;
  t.covariance(2, 2) = t.covariance(3, 3) = sv * sv;
  t.confidence = params_.initial_confidence;
  t.confirmed = false;
  t.hits = t.leg_hits = t.leg_streak = 1;
  t.first_seen_s = t.last_seen_s = t.last_leg_seen_s = stamp_s;
  t.legs_this_cycle = 2;
  t.trunk_this_cycle = false;
  track_updated_.push_back(1);
}

void PersonTracker::start_tracks(double stamp_s) {
  // Trunks with a leftover leg below them first: the trunk is the better centre.
  const int nl = static_cast<int>(legs_.size());
  for (int j = 0; j < static_cast<int>(trunks_.size()); ++j) {
    if (trunk_used_[j]) continue;
    int best = -1;
    double best_d = params_.trunk_leg_max_distance_m;
    for (int k = 0; k < nl; ++k) {
      if (leg_used_[k]) continue;
      const double d = (legs_[k] - trunks_[j]).norm();
      if (d <= best_d) best = k, best_d = d;
    }
    if (best < 0) continue;
    trunk_used_[j] = 1;
    leg_used_[best] = 1;
    // Claim the other leg too, if there is one, so it does not start a second track.
    for (int k = 0; k < nl; ++k)
      if (!leg_used_[k] && (legs_[k] - trunks_[j]).norm() <= params_.trunk_leg_max_distance_m) {
        leg_used_[k] = 1;
        break;
      }
    start_track(trunks_[j], stamp_s);
  }
  // Leftover leg pairs, nearest first (Candidate reused: track = first leg, detection =
  // second leg, cost = their distance).
  candidates_.clear();
  for (int a = 0; a < nl; ++a) {
    if (leg_used_[a]) continue;
    for (int b = a + 1; b < nl; ++b) {
      if (leg_used_[b]) continue;
      const double d = (legs_[a] - legs_[b]).norm();
      if (d <= params_.max_leg_pair_distance_m) candidates_.push_back({d, a, b});
    }
  }
  std::sort(candidates_.begin(), candidates_.end(), cheaper_first<Candidate>);
  for (const Candidate& c : candidates_) {
    if (leg_used_[c.track] || leg_used_[c.detection]) continue;
    leg_used_[c.track] = leg_used_[c.detection] = 1;
    start_track(0.5 * (legs_[c.track] + legs_[c.detection]), stamp_s);
  }
}

void PersonTracker::prune(double stamp_s) {
  const int n = static_cast<int>(tracks_.size());
  for (int i = 0; i < n; ++i) {
    PersonTrack& t = tracks_[i];
    if (t.first_seen_s == stamp_s) continue;  // born this cycle: counted at birth
    if (track_updated_[i]) ++t.hits;
    if (t.legs_this_cycle > 0) {
      ++t.leg_hits;
      ++t.leg_streak;
    } else {
      t.leg_streak = 0;
    }
    if (t.leg_streak >= params_.confirm_hits && t.confidence >= params_.confirm_confidence)
      t.confirmed = true;
  }
  // Duplicates: the younger of two close hypotheses goes (marked by a huge last_seen gap).
  constexpr double kDead = -1e300;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (tracks_[i].last_seen_s == kDead || tracks_[j].last_seen_s == kDead) continue;
      if ((tracks_[i].position_m - tracks_[j].position_m).norm() >= params_.merge_distance_m) continue;
      PersonTrack& a = tracks_[i];
      PersonTrack& b = tracks_[j];
      const bool a_older = a.confirmed != b.confirmed ? a.confirmed : a.id < b.id;
      (a_older ? b : a).last_seen_s = kDead;
    }
  std::erase_if(tracks_, [&](const PersonTrack& t) {
    const double unseen = stamp_s - t.last_seen_s;
    const double max_unseen = !t.confirmed ? params_.tentative_max_unseen_s
                              : t.occluded ? std::max(params_.max_occluded_s, params_.max_unseen_s)
                                           : params_.max_unseen_s;
    return unseen > max_unseen ||
           stamp_s - t.last_leg_seen_s >
               (t.confirmed ? params_.max_unseen_legs_confirmed_s : params_.max_unseen_legs_s);
  });
}

bool PersonTracker::occluded(const Eigen::Vector2d& p_odom, const LaserScan& scan,
                             const Transform2& T_laser_odom) const {
  const Eigen::Vector2d p = T_laser_odom * p_odom;
  const double range = p.norm();
  const int n = static_cast<int>(scan.ranges_m.size());
  if (range < 1e-3 || n == 0 || scan.angle_increment_rad == 0) return false;
  const double angle = std::atan2(p.y(), p.x());
  const double half = std::atan2(params_.occlusion_half_width_m, range);
  const double a = (angle - half - scan.angle_min_rad) / scan.angle_increment_rad;
  const double b = (angle + half - scan.angle_min_rad) / scan.angle_increment_rad;
  const int first = std::max(0, static_cast<int>(std::ceil(std::min(a, b))));
  const int last = std::min(n - 1, static_cast<int>(std::floor(std::max(a, b))));
  int beams = 0, nearer = 0;
  for (int i = first; i <= last; ++i) {
    ++beams;
    const double r = scan.ranges_m[i];
    nearer += std::isfinite(r) && r < range - params_.occlusion_margin_m;
  }
  // Outside the field of view nothing hides it: it has left.
  return beams > 0 && nearer >= params_.occlusion_fraction * beams;
}

void PersonTracker::update(const PeopleInput& in, PeopleOutput& out) {
  const LaserScan* stamp_scan = in.base_scan ? in.base_scan : in.chest_scan;
  const double stamp_s = stamp_scan ? stamp_scan->stamp_s : in.odometry.stamp_s;
  const double dt = has_stamp_ ? stamp_s - last_stamp_s_ : 0.0;
  has_stamp_ = true;
  last_stamp_s_ = stamp_s;
  predict(dt);
  for (PersonTrack& t : tracks_) {
    t.legs_this_cycle = 0;
    t.trunk_this_cycle = false;
  }
  if (dt > 0) {
    const double decay = std::exp(-dt / params_.confidence_decay_s);
    for (PersonTrack& t : tracks_) t.confidence *= decay;
  }

  const Transform2 T_odom_base = pose_of(in.odometry);
  legs_.clear();
  trunks_.clear();
  if (in.base_scan) {
    segment_scan(*in.base_scan, params_.base_segmentation, base_ws_);
    detect_legs(base_ws_.segments, in.base_scan->angle_increment_rad, params_.legs, leg_detections_);
    const Transform2 T_odom_laser = T_odom_base * in.T_base_base_laser;
    for (const Detection& d : leg_detections_) legs_.push_back(T_odom_laser * d.position_m);
  } else {
    base_ws_.segments.clear();
    leg_detections_.clear();
  }
  if (in.chest_scan) {
    segment_scan(*in.chest_scan, params_.chest_segmentation, chest_ws_);
    detect_trunks(chest_ws_.segments, in.chest_scan->angle_increment_rad, params_.trunks, trunk_detections_);
    const Transform2 T_odom_laser = T_odom_base * in.T_base_chest_laser;
    for (const Detection& d : trunk_detections_) trunks_.push_back(T_odom_laser * d.position_m);
  } else {
    chest_ws_.segments.clear();
    trunk_detections_.clear();
  }
  leg_used_.assign(legs_.size(), 0);
  trunk_used_.assign(trunks_.size(), 0);
  const std::size_t nt = tracks_.size();
  track_leg_a_.assign(nt, -1);
  track_leg_b_.assign(nt, -1);
  track_updated_.assign(nt, 0);

  associate_trunks(stamp_s);
  associate_legs(stamp_s);
  start_tracks(stamp_s);
  if (in.base_scan) {
    const Transform2 T_laser_odom = (T_odom_base * in.T_base_base_laser).inverse();
    for (std::size_t i = 0; i < tracks_.size(); ++i)
      tracks_[i].occluded =
          !track_updated_[i] && occluded(tracks_[i].position_m, *in.base_scan, T_laser_odom);
  } else {
    for (std::size_t i = 0; i < tracks_.size(); ++i)
      tracks_[i].occluded = tracks_[i].occluded && !track_updated_[i];
  }
  prune(stamp_s);

  out.stamp_s = stamp_s;
  out.tracks.assign(tracks_.begin(), tracks_.end());
  out.legs_odom_m.assign(legs_.begin(), legs_.end());
  out.trunks_odom_m.assign(trunks_.begin(), trunks_.end());
}

}  // namespace cocarry::people
