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

// The person's own random stream, apart from the base's odometry noise.
constexpr std::uint64_t kHumanStream = 0x4855u;  // "HU"

// Step length from walking speed and body height: l = 0.7 m (H / 1.75 m) (v / 1.3 m/s)^0.42,
// the preferred step length-speed relation (Grieve 1968; Kuo 2001), which still holds at
// very slow speeds (Wu et al. 2019); 0.7 m at 1.3 m/s for a 1.75 m adult.
double step_length_m(double speed_m_s, double body_height_m) {
  const double height = body_height_m > 0 ? body_height_m : 1.75;
  return 0.7 * (height / 1.75) * std::pow(std::max(speed_m_s, 0.05) / 1.3, 0.42);
}

// A hesitation stop blends out of and back into walking over about one slow step.
constexpr double kHesitationBlend_s = 0.4;
// How fast a walker steers back onto their line after their heading wandered off.
constexpr double kSteerBack_s = 3.0;
// Time constant of the body's heading following the walker's intent: about half a stride
// (strides take 1.0-1.2 s at 0.2-0.5 m/s, Grieve & Gear 1966).
constexpr double kHeadingFollow_s = 0.5;
// Below this fraction of their pace a pulling person makes no headway (stuck); above the
// upper one they are getting on again.
constexpr double kStuckRate = 0.1, kMovingRate = 0.5;
// Re-anchoring weighs a heading difference like the lateral offset of the table's ends.
constexpr double kYawWeight_m = 0.3;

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
    case HumanPhase::give_up:
      return "give_up";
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
                       const std::array<Eigen::Vector3d, 2>& grasp_table, double table_height_m,
                       std::uint64_t seed)
    : parcours_(parcours),
      params_(params),
      grasp_table_(grasp_table),
      table_height_m_(table_height_m),
      walk_start_s_(std::numeric_limits<double>::quiet_NaN()),
      dragging_(params.drag_too_hard),
      random_(mix_seed(seed, kHumanStream)),
      gave_up_s_(std::numeric_limits<double>::quiet_NaN()) {
  const double own_speed = params.walk_speed_m_s > 0 ? params.walk_speed_m_s : parcours.human_speed_m_s;
  const double own_turn =
      params.turn_rate_rad_s > 0 ? params.turn_rate_rad_s : parcours.human_turn_rate_rad_s;
  double speed = own_speed * params.speed_scale;
  double turn = own_turn * params.speed_scale;
  cruise_m_s_ = speed;
  step_length_m_ = step_length_m(speed, params.body_height_m);
  if (params.drag_too_hard) {
    speed *= params.drag_speed_factor;
    turn *= params.drag_speed_factor;
  }
  segments_ = plan_route(parcours, speed, turn, params.ramp_s);
  for (const auto& s : segments_) total_s_ += s.duration_s;
  ref_ = target_ = parcours.table_start;
  reach_m_ = std::hypot(grasp_table[0].x(), grasp_table[0].y());
  lift_target_ =
      params.hand_height_m > 0
          ? std::clamp(params.hand_height_m - (table_height_m + grasp_table[0].z()), kMinLift_m, kMaxLift_m)
          : params.lift_height_m;
  gait_ = params.sway_amplitude_m > 0 || params.heading_noise_rad > 0;
  // Where they will hesitate: anywhere between the first and the last tenth of the route.
  const int stops = static_cast<int>(std::lround(params.hesitation_stops));
  for (int i = 0; i < stops; ++i) {
    Hesitation h;
    h.at_ref_s = random_.uniform(0.1, 0.9) * total_s_;
    h.duration_s = random_.uniform(params.hesitation_min_s, params.hesitation_max_s);
    hesitations_.push_back(h);
  }
  std::sort(hesitations_.begin(), hesitations_.end(),
            [](const Hesitation& a, const Hesitation& b) { return a.at_ref_s < b.at_ref_s; });
}

double HumanGuide::hesitation_factor(double now_s) {
  if (hesitation_start_s_ < 0) {
    if (next_hesitation_ >= hesitations_.size() || t_ref_ < hesitations_[next_hesitation_].at_ref_s)
      return 1.0;
    hesitation_start_s_ = now_s;
  }
  const double d = hesitations_[next_hesitation_].duration_s;
  const double u = now_s - hesitation_start_s_;
  if (u < kHesitationBlend_s) return 1.0 - smooth(u / kHesitationBlend_s);
  if (u < kHesitationBlend_s + d) return 0.0;
  if (u < 2 * kHesitationBlend_s + d) return smooth((u - kHesitationBlend_s - d) / kHesitationBlend_s);
  hesitation_start_s_ = -1;
  ++next_hesitation_;
  return 1.0;
}

void HumanGuide::reanchor(const HumanPerception& in) {
  // The point of the route behind them nearest to where the table actually is.
  double best_t = t_ref_, best = std::numeric_limits<double>::infinity();
  for (double t = t_ref_; t >= 0; t -= 0.05) {
    const Pose2 r = reference_at(t);
    const double d = std::hypot(r.x_m - in.table_center.x(), r.y_m - in.table_center.y()) +
                     kYawWeight_m * std::abs(wrap(in.table_yaw_rad - r.yaw_rad));
    if (d < best) {
      best = d;
      best_t = t;
    }
  }
  t_ref_ = best_t;
  ref_ = reference_at(t_ref_);
  anchor_offset_ = {in.table_center.x() - ref_.x_m, in.table_center.y() - ref_.y_m,
                    wrap(in.table_yaw_rad - ref_.yaw_rad)};
  anchor_led_m_ = led_m_;
  has_prev_ = false;  // the lead jumps: no damping kick from it
  ++reanchors_;
  ++reanchors_total_;
}

void HumanGuide::update_gait(double dt_s, double ref_speed_m_s) {
  const bool moving = ref_speed_m_s > 0.01;
  if (params_.sway_amplitude_m > 0) {
    // The sway fades in and out with their pace (over about a step).
    sway_gain_ +=
        (std::min(1.0, ref_speed_m_s / (0.5 * cruise_m_s_)) - sway_gain_) * std::min(1.0, dt_s / 0.5);
  }
  if (params_.heading_noise_rad > 0) {
    const double tau = params_.heading_noise_time_s;
    const double n = random_.normal();
    if (moving) {
      heading_drift_rad_ +=
          -heading_drift_rad_ * dt_s / tau + params_.heading_noise_rad * std::sqrt(2 * dt_s / tau) * n;
      // The body follows the wandering intent smoothly: the heading of a walking person
      // turns over about a step, it does not jitter from one millisecond to the next (the
      // drift itself, a random walk pulled back, has no bounded rate: differentiated by
      // the hands' damping it made force spikes of up to 2 x 150 N, on every partner alike).
      heading_error_rad_ += (heading_drift_rad_ - heading_error_rad_) * std::min(1.0, dt_s / kHeadingFollow_s);
      heading_offset_m_ +=
          (ref_speed_m_s * std::sin(heading_error_rad_) - heading_offset_m_ / kSteerBack_s) * dt_s;
    } else {
      heading_drift_rad_ -= heading_drift_rad_ * dt_s / tau;
      heading_error_rad_ += (heading_drift_rad_ - heading_error_rad_) * std::min(1.0, dt_s / kHeadingFollow_s);
      heading_offset_m_ -= heading_offset_m_ * dt_s / kSteerBack_s;
    }
  }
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
    stuck_for_s_ = 0;
  };

  switch (phase_) {
    case HumanPhase::wait_for_grasp:
      if (in.robot_grasped) enter(HumanPhase::lift);
      break;
    case HumanPhase::lift: {
      const double u = (in_phase - params_.lift_delay_s) / params_.lift_duration_s;
      lift_ = lift_target_ * smooth(u);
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
      bool held_back = false;
      if (!dragging_) {
        const Eigen::Vector3d f = desired_prev_[0] - in.grasp_world[0] + desired_prev_[1] - in.grasp_world[1];
        const double lag = 0.5 * std::hypot(f.x(), f.y());
        const double force = 2 * params_.hand_stiffness_n_m * lag;
        rate = std::clamp((params_.stop_force_n - force) / (params_.stop_force_n - params_.comfort_force_n),
                          0.0, 1.0);
        if (lag > params_.max_lag_m ||
            std::abs(wrap(in.table_yaw_rad - target_.yaw_rad)) > params_.max_yaw_lag_rad)
          rate = 0;
        held_back = rate < kStuckRate;
        // The route was planned at the dragging speed; walk it at their normal one.
        if (params_.drag_too_hard) rate /= params_.drag_speed_factor;
      }
      if (!hesitations_.empty()) rate *= hesitation_factor(in.now_s);
      // Stuck: held back for stuck_s. Re-anchor on the table, or give up after enough
      // fruitless restarts.
      if (held_back) {
        stuck_for_s_ += dt_s;
      } else if (rate > kMovingRate) {
        stuck_for_s_ = 0;
      }
      if (stuck_for_s_ >= params_.stuck_s) {
        stuck_for_s_ = 0;
        if (reanchors_ >= static_cast<int>(std::lround(params_.give_up_reanchors))) {
          gave_up_s_ = in.now_s;
          enter(HumanPhase::give_up);
          break;
        }
        reanchor(in);
      }
      const Pose2 before = reference_at(t_ref_);
      t_ref_ = std::min(total_s_, t_ref_ + rate * dt_s);
      ref_ = reference_at(t_ref_);
      const double step_m = std::hypot(ref_.x_m - before.x_m, ref_.y_m - before.y_m);
      walked_m_ += step_m + 0.3 * std::abs(wrap(ref_.yaw_rad - before.yaw_rad));
      if (gait_) update_gait(dt_s, step_m / dt_s);
      // Their own way along the route: turning in place they walk around the table's centre.
      led_m_ += step_m + reach_m_ * std::abs(wrap(ref_.yaw_rad - before.yaw_rad));
      if (reanchors_ > 0 && led_m_ - anchor_led_m_ >= params_.reanchor_blend_m) reanchors_ = 0;  // got on
      const double t_walk = in.now_s - walk_start_s_;
      if (params_.hold_too_low_drop_m > 0) {
        const double a = t_walk - params_.hold_too_low_at_s;
        const double sag = smooth(a) - smooth(a - params_.hold_too_low_duration_s);
        lift_ = lift_target_ - params_.hold_too_low_drop_m * sag;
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
    case HumanPhase::give_up: {
      // They set their end down and let go (if the robot holds its end up, they let go
      // once their arms are down anyway).
      const double u = in_phase / params_.lower_duration_s;
      lift_ = lift_from_ * (1.0 - smooth(u)) - 0.02 * smooth(u);
      if (u >= 1 && (in.own_legs_on_floor || u >= 2)) phase_ = HumanPhase::done;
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

  // Where they lead the table: the route's pose, plus what is left of a re-anchoring
  // offset and their gait.
  target_ = ref_;
  if (reanchors_total_ > 0) {
    const double blend = std::max(0.0, 1.0 - (led_m_ - anchor_led_m_) / params_.reanchor_blend_m);
    target_.x_m += blend * anchor_offset_.x_m;
    target_.y_m += blend * anchor_offset_.y_m;
    target_.yaw_rad += blend * anchor_offset_.yaw_rad;
  }
  if (gait_) {
    const double sway = params_.sway_amplitude_m * sway_gain_ * std::sin(M_PI * walked_m_ / step_length_m_) +
                        heading_offset_m_;
    target_.x_m -= std::sin(ref_.yaw_rad) * sway;
    target_.y_m += std::cos(ref_.yaw_rad) * sway;
    target_.yaw_rad += heading_error_rad_;
  }
  const double c = std::cos(target_.yaw_rad), s = std::sin(target_.yaw_rad);
  act.holding = true;
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d& g = grasp_table_[i];
    const Eigen::Vector3d desired(target_.x_m + c * g.x() - s * g.y(), target_.y_m + s * g.x() + c * g.y(),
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
