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
// A person's gait (sway, heading noise, hesitation stops, hand height; all off by
// default) and how they cope with a partner who does not come along (re-anchoring,
// giving up) are described with their sources in sim/world/README.md; population.hpp
// samples whole partners.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "sim/world/parcours.hpp"
#include "sim/world/sim_random.hpp"

namespace cocarry::sim {

struct HumanParams {
  // This person's cruise speed of the table centre [m/s] and turning rate in place
  // [rad/s]; 0: the parcours' (`human.speed`, `human.turn_rate_deg_s`). Times speed_scale.
  double walk_speed_m_s = 0.0;
  double turn_rate_rad_s = 0.0;
  double speed_scale = 1.0;           // times the walking speed and turning rate
  double ramp_s = 1.5;                // minimum-jerk start and stop of each segment
  double hand_stiffness_n_m = 300.0;  // horizontal impedance of each hand
  double hand_damping_n_s_m = 60.0;
  double vertical_stiffness_n_m = 3000.0;
  double vertical_damping_n_s_m = 150.0;
  double max_hand_force_n = 150.0;  // per hand
  double lift_height_m = 0.15;      // above standing height, at the human's end (unless hand_height_m)
  // Height of the hands above the floor while carrying [m] (from the body height); 0:
  // lift_height_m above the table's standing height. Otherwise the lift is this minus
  // the grasp height, within [kMinLift_m, kMaxLift_m].
  double hand_height_m = 0.0;
  // Body height [m] for the rendered figure (legs, trunk, shoulders scale with it); 0:
  // the standard figure (walking_person.hpp).
  double body_height_m = 0.0;
  double lift_delay_s = 1.0;  // after the robot has grasped with both hands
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

  // Gait. Lateral sway of the hands with the body's centre of mass, one period per
  // stride (two steps), amplitude [m]; 0: none. Step length from the walking speed and
  // body height (README).
  double sway_amplitude_m = 0.0;
  // Heading noise while walking: the direction they walk in wanders (an Ornstein-
  // Uhlenbeck process of this standard deviation [rad] and correlation time [s]) and they
  // steer back onto the route; 0: none.
  double heading_noise_rad = 0.0;
  double heading_noise_time_s = 2.0;
  // Hesitation stops: this many (a whole number, 0..10) at random points of the route,
  // each standing still for a random time in [hesitation_min_s, hesitation_max_s].
  double hesitation_stops = 0.0;
  double hesitation_min_s = 0.5;
  double hesitation_max_s = 2.0;

  // A person who cannot get on does not wait forever. When their progress along the
  // route has stopped for stuck_s while they pull (the table lags or resists), they
  // accept where the table is: the reference jumps back to the point of the route
  // nearest the table and they steer from the table's actual pose back onto the route
  // over the next reanchor_blend_m of walking. After give_up_reanchors such restarts
  // without getting that far they set their end down and let go (the trial fails).
  // Never forward: progress is not credited, and the goal is the same.
  double stuck_s = 6.0;
  double reanchor_blend_m = 1.0;
  double give_up_reanchors = 3.0;  // a whole number; 0: give up at the first stall
};

// Bounds of the lift when it follows from hand_height_m: at least enough for the legs
// to clear the floor comfortably, at most what arms bent at the elbow add (README).
inline constexpr double kMinLift_m = 0.05;
inline constexpr double kMaxLift_m = 0.35;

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
  give_up,  // stuck for good: set their end down, then let go (then done)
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
  // seed: the person's own randomness (gait noise, where they hesitate), from
  // WorldParams::seed; nothing is drawn while the gait features are off.
  HumanGuide(const Parcours& parcours, const HumanParams& params,
             const std::array<Eigen::Vector3d, 2>& grasp_table, double table_height_m,
             std::uint64_t seed = 1);

  HumanAction step(const HumanPerception& in, double dt_s);

  HumanPhase phase() const { return phase_; }
  double walk_start_s() const { return walk_start_s_; }  // NaN until the first step
  bool route_done() const { return t_ref_ >= total_s_; }
  const Pose2& reference() const { return ref_; }  // the route's table pose they are at
  // Where they lead the table: the reference with their gait (sway, heading noise) and
  // the re-anchoring offset added.
  const Pose2& target() const { return target_; }
  double lift_target_m() const { return lift_target_; }
  int reanchors() const { return reanchors_total_; }  // how often they re-anchored
  double gave_up_s() const { return gave_up_s_; }     // sim time they gave up; NaN: never
  double lift_m() const { return lift_; }
  const std::vector<RouteSegment>& segments() const { return segments_; }
  double route_duration_s() const { return total_s_; }
  double distance_walked_m() const { return walked_m_; }
  // Since letting go in walk_away: how far they walked off, in the world (x, y).
  Eigen::Vector2d away_displacement_m() const { return away_m_ * away_direction_; }

 private:
  Pose2 reference_at(double t) const;
  // Rate factor of the current hesitation stop (1: none); advances their bookkeeping.
  double hesitation_factor(double now_s);
  void reanchor(const HumanPerception& in);
  void update_gait(double dt_s, double ref_speed_m_s);

  struct Hesitation {
    double at_ref_s = 0;  // route time at which they stop
    double duration_s = 0;
  };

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

  double lift_target_ = 0;  // how high they lift their end
  Pose2 target_;
  SimRandom random_;
  bool gait_ = false;         // any of sway, heading noise
  double cruise_m_s_ = 0.35;  // their cruise speed along the route
  double step_length_m_ = 0.5;
  double sway_gain_ = 0;                 // 0..1, follows their walking speed
  double heading_drift_rad_ = 0;         // heading noise state: where they mean to head
  double heading_error_rad_ = 0;         // ... and where the body heads, following it smoothly
  double heading_offset_m_ = 0;          // lateral drift it causes
  std::vector<Hesitation> hesitations_;  // in route order
  std::size_t next_hesitation_ = 0;
  double hesitation_start_s_ = -1;  // sim time the current one began; < 0: none
  double stuck_for_s_ = 0;
  Pose2 anchor_offset_{0, 0, 0};  // re-anchoring offset (table pose - route pose)
  double reach_m_ = 0.5;          // table centre to their hands
  double led_m_ = 0;              // their way along the route (turning: around the table's centre)
  double anchor_led_m_ = 0;       // led_m_ at the last re-anchoring
  int reanchors_ = 0;             // since they last got on
  int reanchors_total_ = 0;
  double gave_up_s_;
};

}  // namespace cocarry::sim
