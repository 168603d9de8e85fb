#pragma once
// The human guide. They hold the table's +x end and lead it along the parcours route: a
// reference pose of the table moves along the route (straight segments with minimum-jerk
// starts and stops, turns in place at the corners) and their hands are an impedance that
// pulls their end of the table toward where the reference puts it. They lift after the
// robot has grasped, start walking when the table is level, slow down or wait when the
// interaction force exceeds their comfort level, and lower the table at the goal.
// The paper's failure cases are staged by parameters: `hold_too_low_*` (the human sags
// while walking, so a pitch-based lowering detector fires early) and `drag_too_hard` (the
// human ignores the table's resistance and walks faster, so the robot's grip slips; they
// set their end down and wait while the robot regrasps); `walk_away_at_s` stages an
// unrecoverable one (the human lets go and leaves).

#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "sim/world/parcours.hpp"

namespace cocarry::sim {

struct HumanParams {
  double speed_scale = 1.0;           // times the parcours' walking speed
  double ramp_s = 1.5;                // minimum-jerk start and stop of each segment
  double hand_stiffness_n_m = 300.0;  // horizontal impedance of each hand
  double hand_damping_n_s_m = 60.0;
  double vertical_stiffness_n_m = 3000.0;
  double vertical_damping_n_s_m = 150.0;
  double max_hand_force_n = 150.0;  // per hand
  double lift_height_m = 0.15;      // above standing height, at the human's end
  double lift_delay_s = 1.0;        // after the robot has grasped with both hands
  double lift_duration_s = 1.5;
  double level_tolerance_rad = 0.05;  // starts walking once the table is this level ...
  double partner_timeout_s = 10.0;    // ... or after this long
  double comfort_force_n = 35.0;      // horizontal hand force (both hands) above which they slow down
  double stop_force_n = 70.0;         // ... and at which they wait
  double max_lag_m = 0.3;             // they also wait when their end lags the reference this much
  double max_yaw_lag_rad = 0.25;      // ... or the table's heading lags the reference this much
  double goal_wait_s = 5.0;           // at most this long at the end of the route before lowering anyway
  double lower_duration_s = 1.5;
  double release_delay_s = 0.5;  // lets go this long after their end touched the floor
  // Failure case "holds the table too low": while walking, from `at_s` after the first step,
  // the hands drop by `drop_m` for `duration_s`, then come back up.
  double hold_too_low_drop_m = 0.0;
  double hold_too_low_at_s = 5.0;
  double hold_too_low_duration_s = 4.0;
  // Failure case "drags too hard": no slowing down or waiting, walking faster, until the
  // robot's grip slips off (then they noticed and walk normally).
  bool drag_too_hard = false;
  double drag_speed_factor = 2.0;
  // When the robot lets go of its end while walking, they stop and set their end down
  // too, wait for the robot to grasp again, lift again and walk on.
  bool wait_for_regrasp = true;
  // Failure case "lets go and walks away" (unrecoverable): `walk_away_at_s` after the
  // first step they let go of the table and walk on without it at walk_away_speed_m_s.
  // Negative: never.
  double walk_away_at_s = -1.0;
  double walk_away_speed_m_s = 0.8;
};

enum class HumanPhase {
  wait_for_grasp,
  lift,
  wait_for_partner,
  walk,
  at_goal,
  lower,
  release,
  done,
  set_down,  // the robot let go while walking: set their end down (then wait_for_grasp)
  walk_away,
};
const char* to_string(HumanPhase phase);

// One piece of the reference: a straight move or a turn in place.
struct RouteSegment {
  bool turn = false;
  Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();
  double yaw_from = 0, yaw_to = 0;
  double duration_s = 0;
  double ramp_s = 0;
  double peak_rate = 0;  // m/s or rad/s
};

// Splits a route into turns and moves for the given speeds. The table faces along each
// move (its +x toward the direction of travel) and ends at the goal's yaw.
std::vector<RouteSegment> plan_route(const Parcours& parcours, double speed_m_s, double turn_rate_rad_s,
                                     double ramp_s);

// Distance covered after t of a segment that lasts `duration` with peak rate `rate` and
// minimum-jerk ramps of `ramp` (total = rate * (duration - ramp)).
double ramped_progress(double t, double duration, double ramp, double rate);

// What the human does to the table in one step: a force at each of their two grasp points.
struct HumanAction {
  std::array<Eigen::Vector3d, 2> force_n{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  bool holding = false;
};

// What the human perceives (they see and feel the table and the robot).
struct HumanPerception {
  double now_s = 0;
  bool robot_grasped = false;
  double table_pitch_rad = 0;
  double table_yaw_rad = 0;
  std::array<Eigen::Vector3d, 2> grasp_world{};  // their grasp points on the table
  std::array<Eigen::Vector3d, 2> grasp_velocity{};
  Eigen::Vector2d table_center = Eigen::Vector2d::Zero();
  bool own_legs_on_floor = true;
};

class HumanGuide {
 public:
  HumanGuide(const Parcours& parcours, const HumanParams& params,
             const std::array<Eigen::Vector3d, 2>& grasp_table, double table_height_m);

  HumanAction step(const HumanPerception& in, double dt_s);

  HumanPhase phase() const { return phase_; }
  double walk_start_s() const { return walk_start_s_; }  // NaN until the first step
  bool route_done() const { return t_ref_ >= total_s_; }
  const Pose2& reference() const { return ref_; }  // desired table pose
  double lift_m() const { return lift_; }
  const std::vector<RouteSegment>& segments() const { return segments_; }
  double route_duration_s() const { return total_s_; }
  double distance_walked_m() const { return walked_m_; }
  // Since letting go in walk_away: how far they walked off, in the world (x, y).
  Eigen::Vector2d away_displacement_m() const { return away_m_ * away_direction_; }

 private:
  Pose2 reference_at(double t) const;

  Parcours parcours_;
  HumanParams params_;
  std::array<Eigen::Vector3d, 2> grasp_table_;
  double table_height_m_;
  std::vector<RouteSegment> segments_;
  double total_s_ = 0;
  HumanPhase phase_ = HumanPhase::wait_for_grasp;
  double phase_start_s_ = 0;
  double walk_start_s_;
  double t_ref_ = 0;
  Pose2 ref_;
  double lift_ = 0, lift_from_ = 0;
  std::array<Eigen::Vector3d, 2> desired_prev_{};
  bool has_prev_ = false;
  double walked_m_ = 0;
  bool dragging_ = false;  // drag_too_hard until the robot's grip slipped
  double away_m_ = 0;
  Eigen::Vector2d away_direction_ = Eigen::Vector2d::UnitX();
};

}  // namespace cocarry::sim
