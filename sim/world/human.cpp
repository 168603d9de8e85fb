#include "sim/world/human.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cocarry::sim {
namespace {

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Minimum-jerk blend 0 -> 1 (Flash & Hogan) and its integral.
double smooth(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}
double smooth_integral(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return u - 0.5;
  return u * u * u * u * (2.5 - 3 * u + u * u);
}

}  // namespace

const char* to_string(HumanPhase phase) {
  switch (phase) {
    case HumanPhase::wait_for_grasp:
      return "wait_for_grasp";
    case HumanPhase::lift:
      return "lift";
    case HumanPhase::wait_for_partner:
      return "wait_for_partner";
    case HumanPhase::walk:
      return "walk";
    case HumanPhase::at_goal:
      return "at_goal";
    case HumanPhase::lower:
      return "lower";
    case HumanPhase::release:
      return "release";
    case HumanPhase::done:
      return "done";
    case HumanPhase::set_down:
      return "set_down";
    case HumanPhase::walk_away:
      return "walk_away";
  }
  return "?";
}

double ramped_progress(double t, double duration, double ramp, double rate) {
  // The rate rises and falls with minimum-jerk blends; the two overlap on short segments.
  t = std::clamp(t, 0.0, duration);
  return rate * ramp * (smooth_integral(t / ramp) - smooth_integral((t - duration + ramp) / ramp));
}

std::vector<RouteSegment> plan_route(const Parcours& p, double speed, double turn_rate, double ramp) {
  std::vector<RouteSegment> out;
  double yaw = p.table_start.yaw_rad;
  auto add_turn = [&](const Eigen::Vector2d& at, double to_yaw) {
    const double delta = wrap(to_yaw - yaw);
    if (std::abs(delta) < 1e-3) return;
    RouteSegment s;
    s.turn = true;
    s.from = s.to = at;
    s.yaw_from = yaw;
    s.yaw_to = yaw + delta;
    s.ramp_s = ramp;
    s.peak_rate = turn_rate;
    s.duration_s = std::abs(delta) / turn_rate + ramp;
    out.push_back(s);
    yaw = s.yaw_to;
  };
  for (std::size_t i = 0; i + 1 < p.route_m.size(); ++i) {
    const Eigen::Vector2d a = p.route_m[i], b = p.route_m[i + 1];
    const Eigen::Vector2d d = b - a;
    add_turn(a, std::atan2(d.y(), d.x()));
    RouteSegment s;
    s.from = a;
    s.to = b;
    s.yaw_from = s.yaw_to = yaw;
    s.ramp_s = ramp;
    s.peak_rate = speed;
    s.duration_s = d.norm() / speed + ramp;
    out.push_back(s);
  }
  add_turn(p.route_m.back(), p.goal.table.yaw_rad);
  return out;
}

HumanGuide::HumanGuide(const Parcours& parcours, const HumanParams& params,
                       const std::array<Eigen::Vector3d, 2>& grasp_table, double table_height_m)
    : parcours_(parcours),
      params_(params),
      grasp_table_(grasp_table),
      table_height_m_(table_height_m),
      walk_start_s_(std::numeric_limits<double>::quiet_NaN()),
      dragging_(params.drag_too_hard) {
  double speed = parcours.human_speed_m_s * params.speed_scale;
  double turn = parcours.human_turn_rate_rad_s * params.speed_scale;
  if (params.drag_too_hard) {
    speed *= params.drag_speed_factor;
    turn *= params.drag_speed_factor;
  }
  segments_ = plan_route(parcours, speed, turn, params.ramp_s);
  for (const auto& s : segments_) total_s_ += s.duration_s;
  ref_ = parcours.table_start;
}

Pose2 HumanGuide::reference_at(double t) const {
  Pose2 pose = parcours_.table_start;
  for (const RouteSegment& s : segments_) {
    const double local = std::min(t, s.duration_s);
    const double progress = ramped_progress(local, s.duration_s, s.ramp_s, s.peak_rate);
    if (s.turn) {
      pose = {s.from.x(), s.from.y(), s.yaw_from + std::copysign(progress, s.yaw_to - s.yaw_from)};
    } else {
      const double length = (s.to - s.from).norm();
      const Eigen::Vector2d p = s.from + (s.to - s.from) * std::min(1.0, progress / length);
      pose = {p.x(), p.y(), s.yaw_from};
    }
    if (t <= s.duration_s) break;
    t -= s.duration_s;
  }
  return pose;
}

HumanAction HumanGuide::step(const HumanPerception& in, double dt_s) {
  HumanAction act;
  const double in_phase = in.now_s - phase_start_s_;
  auto enter = [&](HumanPhase next) {
    phase_ = next;
    phase_start_s_ = in.now_s;
    lift_from_ = lift_;
  };

  switch (phase_) {
    case HumanPhase::wait_for_grasp:
      if (in.robot_grasped) enter(HumanPhase::lift);
      break;
    case HumanPhase::lift: {
      const double u = (in_phase - params_.lift_delay_s) / params_.lift_duration_s;
      lift_ = params_.lift_height_m * smooth(u);
      if (u >= 1) enter(HumanPhase::wait_for_partner);
      break;
    }
    case HumanPhase::wait_for_partner:
      if ((std::abs(in.table_pitch_rad) < params_.level_tolerance_rad && in_phase > 0.5) ||
          in_phase > params_.partner_timeout_s) {
        enter(HumanPhase::walk);
        if (std::isnan(walk_start_s_)) walk_start_s_ = in.now_s;  // not again after a regrasp
      }
      break;
    case HumanPhase::walk: {
      if (params_.wait_for_regrasp && !in.robot_grasped) {
        dragging_ = false;  // they noticed
        enter(HumanPhase::set_down);
        break;
      }
      // Interaction force of the previous step decides how fast they dare to go on.
      double rate = 1.0;
      if (!dragging_) {
        const Eigen::Vector3d f = desired_prev_[0] - in.grasp_world[0] + desired_prev_[1] - in.grasp_world[1];
        const double lag = 0.5 * std::hypot(f.x(), f.y());
        const double force = 2 * params_.hand_stiffness_n_m * lag;
        rate = std::clamp((params_.stop_force_n - force) / (params_.stop_force_n - params_.comfort_force_n),
                          0.0, 1.0);
        if (lag > params_.max_lag_m ||
            std::abs(wrap(in.table_yaw_rad - ref_.yaw_rad)) > params_.max_yaw_lag_rad)
          rate = 0;
        // The route was planned at the dragging speed; walk it at their normal one.
        if (params_.drag_too_hard) rate /= params_.drag_speed_factor;
      }
      const Pose2 before = reference_at(t_ref_);
      t_ref_ = std::min(total_s_, t_ref_ + rate * dt_s);
      ref_ = reference_at(t_ref_);
      walked_m_ += std::hypot(ref_.x_m - before.x_m, ref_.y_m - before.y_m) +
                   0.3 * std::abs(wrap(ref_.yaw_rad - before.yaw_rad));
      const double t_walk = in.now_s - walk_start_s_;
      if (params_.hold_too_low_drop_m > 0) {
        const double a = t_walk - params_.hold_too_low_at_s;
        const double sag = smooth(a) - smooth(a - params_.hold_too_low_duration_s);
        lift_ = params_.lift_height_m - params_.hold_too_low_drop_m * sag;
      }
      if (params_.walk_away_at_s >= 0 && t_walk >= params_.walk_away_at_s) {
        away_direction_ = Eigen::Vector2d(std::cos(in.table_yaw_rad), std::sin(in.table_yaw_rad));
        enter(HumanPhase::walk_away);
      } else if (t_ref_ >= total_s_) {
        enter(HumanPhase::at_goal);
      }
      break;
    }
    case HumanPhase::set_down: {
      const double u = in_phase / params_.lower_duration_s;
      lift_ = lift_from_ * (1.0 - smooth(u));
      if (u >= 1 && in.own_legs_on_floor) enter(HumanPhase::wait_for_grasp);
      break;
    }
    case HumanPhase::walk_away:
      away_m_ += params_.walk_away_speed_m_s * dt_s;
      has_prev_ = false;
      return act;  // not holding
    case HumanPhase::at_goal: {
      const Eigen::Vector2d goal(parcours_.goal.table.x_m, parcours_.goal.table.y_m);
      if ((in.table_center - goal).norm() < 0.5 * parcours_.goal.tolerance_m ||
          in_phase > params_.goal_wait_s)
        enter(HumanPhase::lower);
      break;
    }
    case HumanPhase::lower: {
      // Down to slightly below standing height, so the legs are pressed onto the floor.
      const double u = in_phase / params_.lower_duration_s;
      lift_ = lift_from_ + (-0.02 - lift_from_) * smooth(u);
      if (u >= 1 && in.own_legs_on_floor && in_phase > params_.lower_duration_s + params_.release_delay_s)
        enter(HumanPhase::release);
      break;
    }
    case HumanPhase::release:
    case HumanPhase::done:
      phase_ = HumanPhase::done;
      has_prev_ = false;
      return act;
  }

  if (phase_ == HumanPhase::wait_for_grasp) {
    // Hands rest on the table without pushing.
    has_prev_ = false;
    act.holding = true;
    return act;
  }

  const double c = std::cos(ref_.yaw_rad), s = std::sin(ref_.yaw_rad);
  act.holding = true;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d& g = grasp_table_[i];
    const Eigen::Vector3d desired(ref_.x_m + c * g.x() - s * g.y(), ref_.y_m + s * g.x() + c * g.y(),
                                  table_height_m_ + lift_ + g.z());
    const Eigen::Vector3d desired_velocity =
        has_prev_ ? Eigen::Vector3d((desired - desired_prev_[i]) / dt_s) : Eigen::Vector3d::Zero();
    desired_prev_[i] = desired;
    const Eigen::Vector3d e = desired - in.grasp_world[i];
    const Eigen::Vector3d de = desired_velocity - in.grasp_velocity[i];
    Eigen::Vector3d f(params_.hand_stiffness_n_m * e.x() + params_.hand_damping_n_s_m * de.x(),
                      params_.hand_stiffness_n_m * e.y() + params_.hand_damping_n_s_m * de.y(),
                      params_.vertical_stiffness_n_m * e.z() + params_.vertical_damping_n_s_m * de.z());
    const double n = f.norm();
    if (n > params_.max_hand_force_n) f *= params_.max_hand_force_n / n;
    act.force_n[i] = f;
  }
  has_prev_ = true;
  return act;
}

}  // namespace cocarry::sim
