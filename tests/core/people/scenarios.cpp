#include "tests/core/people/scenarios.hpp"

#include <cmath>

namespace cocarry::people::synth {
namespace {

Eigen::Isometry2d pose(double x, double y, double yaw) {
  return Eigen::Translation2d(x, y) * Eigen::Rotation2Dd(yaw);
}

void add_table(const Eigen::Isometry2d& T_world_table, bool square, Layer& layer) {
  int index = 0;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector2d leg =
          T_world_table * Eigen::Vector2d(sx * (0.5 * kTableLength_m - kTableLegInset_m),
                                          sy * (0.5 * kTableWidth_m - kTableLegInset_m));
      const Tag tag{Label::table_leg, index++};
      if (square) {
        layer.add_square(leg, 0.04, Eigen::Rotation2Dd(T_world_table.linear()).angle(), tag);
      } else {
        layer.circles.push_back({leg, 0.02, tag});
      }
    }
}

std::vector<LineSegment> room(double x0, double y0, double x1, double y1) {
  const Tag w{Label::wall, 0};
  return {{{x0, y0}, {x1, y0}, w}, {{x1, y0}, {x1, y1}, w}, {{x1, y1}, {x0, y1}, w}, {{x0, y1}, {x0, y0}, w}};
}

}  // namespace

int frame_count(const Scenario& s) { return static_cast<int>(std::floor(s.duration_s * s.rate_hz)) + 1; }

void render_frame(const Scenario& s, int k, std::mt19937& rng, Frame& f) {
  const double t = k / s.rate_hz;
  f.stamp_s = t;
  double yaw = 0;
  const Eigen::Vector2d p = s.robot_path.point_at(s.robot_path.arc_length_at(t), &yaw);
  f.T_world_base = pose(p.x(), p.y(), yaw);
  f.T_odom_world = s.T_odom_world * Eigen::Rotation2Dd(s.odom_yaw_drift_rad_s * t);
  const Eigen::Isometry2d T_odom_base = f.T_odom_world * f.T_world_base;
  f.odometry.stamp_s = t;
  f.odometry.x_m = T_odom_base.translation().x();
  f.odometry.y_m = T_odom_base.translation().y();
  f.odometry.yaw_rad = Eigen::Rotation2Dd(T_odom_base.linear()).angle();
  f.T_world_table = s.table_carried ? f.T_world_base * kT_base_table : s.T_world_table;
  f.T_odom_table = f.T_odom_world * f.T_world_table;

  Layer& base = f.base_layer;
  Layer& chest = f.chest_layer;
  base.clear();
  chest.clear();
  for (const LineSegment& w : s.walls) {
    base.segments.push_back(w);
    chest.segments.push_back(w);
  }
  for (const Circle& c : s.obstacles) base.circles.push_back(c);
  for (const Circle& c : s.pillars) {
    base.circles.push_back(c);
    chest.circles.push_back(c);
  }
  add_table(f.T_world_table, s.square_table_legs, base);
  // The robot's own wheels seen by the base laser at the edges of its field of view.
  for (double side : {-1.0, 1.0})
    base.circles.push_back(
        {f.T_world_base * Eigen::Vector2d(0.12, side * 0.2), 0.03, {Label::robot_part, 0}});
  f.people.clear();
  for (const WalkingPerson& person : s.people) {
    person.add_to(t, &base, &chest);
    PersonTruth& truth = f.people.emplace_back();
    truth.id = person.id;
    const Eigen::Vector2d p_world = person.position_at(t);
    truth.range_m = ((f.T_world_base * kT_base_base_laser).inverse() * p_world).norm();
    truth.position_m = f.T_odom_world * p_world;
    truth.velocity_m_s =
        f.T_odom_world.linear() * (person.position_at(t + 0.05) - person.position_at(t - 0.05)) / 0.1;
  }

  render(base, f.T_world_base * kT_base_base_laser, s.base_model, t, rng, f.base_scan, &f.base_tags);
  render(chest, f.T_world_base * kT_base_chest_laser, s.chest_model, t, rng, f.chest_scan, &f.chest_tags);
  for (PersonTruth& truth : f.people) {
    for (const Tag& tag : f.base_tags)
      if (tag.label == Label::leg && tag.owner == truth.id) ++truth.leg_beams;
    for (const Tag& tag : f.chest_tags)
      if (tag.label == Label::trunk && tag.owner == truth.id) ++truth.trunk_beams;
  }
}

std::vector<Scenario> standard_scenarios() {
  std::vector<Scenario> out;
  const std::vector<Circle> disks = {{{2.6, -1.6}, 0.25, {Label::obstacle, 0}},
                                     {{0.6, 1.7}, 0.2, {Label::obstacle, 1}},
                                     {{4.2, 1.2}, 0.3, {Label::obstacle, 2}}};
  {
    // The robot waits behind a standing table; the partner walks up to its far end and
    // stops; a passer-by crosses behind, close to the partner.
    Scenario s;
    s.name = "approach";
    s.duration_s = 12;
    s.robot_path = {{{0.0, 0.0}}, 0.0, 0.0};
    s.T_world_table = pose(0.85, 0.0, 0.0);
    s.people.push_back({1, {{{2.0, 3.0}, {1.75, 0.0}}, 0.9, 1.0}, 0.055});
    s.people.push_back({2, {{{3.2, -3.0}, {2.6, 3.5}}, 1.2, 3.5}, 0.05});
    s.partner_id = 1;
    s.obstacles = disks;
    s.pillars = {{{3.8, -2.2}, 0.2, {Label::pillar, 0}}};
    s.walls = room(-2.0, -3.6, 5.5, 4.1);
    out.push_back(s);
  }
  {
    // Carrying along a corridor: the partner leads 1.7 m ahead of the robot base; a
    // passer-by crosses in front of the partner, another walks past in the opposite
    // direction.
    Scenario s;
    s.name = "carry_straight";
    s.odom_yaw_drift_rad_s = 0.01;
    s.duration_s = 14;
    s.table_carried = true;
    s.square_table_legs = true;
    s.robot_path = {{{0.0, 0.0}, {8.0, 0.0}}, 0.45, 1.0};
    s.people.push_back({1, {{{1.7, 0.0}, {9.7, 0.0}}, 0.45, 1.0}, 0.06});
    s.people.push_back({2, {{{5.5, -2.2}, {5.0, 2.4}}, 1.1, 2.5}, 0.05});
    s.people.push_back({3, {{{9.0, 0.9}, {-1.0, 1.1}}, 1.0, 3.5}, 0.055});
    s.partner_id = 1;
    s.obstacles = {{{4.0, -1.8}, 0.25, {Label::obstacle, 0}}, {{7.0, 1.9}, 0.2, {Label::obstacle, 1}}};
    s.pillars = {{{8.5, -1.9}, 0.2, {Label::pillar, 0}}};
    s.walls = room(-2.0, -2.5, 12.0, 2.5);
    out.push_back(s);
  }
  {
    // A 90 degree turn around an obstacle (parcours 1): the partner walks the path
    // 1.7 m ahead of the robot.
    Scenario s;
    s.name = "carry_turn";
    s.T_odom_world = pose(1.0, -2.0, 0.6);
    s.duration_s = 16;
    s.table_carried = true;
    const std::vector<Eigen::Vector2d> route = {{0.0, 0.0}, {3.0, 0.0}, {3.0, 4.0}};
    s.robot_path = {route, 0.4, 0.0};
    s.people.push_back({1, {route, 0.4, -1.7 / 0.4}, 0.055});
    s.people.push_back({2, {{{5.5, 3.0}, {0.5, 2.6}}, 1.0, 4.0}, 0.05});
    s.partner_id = 1;
    s.obstacles = {{{1.8, 1.6}, 0.3, {Label::obstacle, 0}}};
    s.walls = room(-1.5, -1.5, 6.0, 7.0);
    out.push_back(s);
  }
  {
    // Two people cross in front of the robot, passing 0.5 m apart.
    Scenario s;
    s.name = "crossing";
    s.duration_s = 9;
    s.robot_path = {{{0.0, 0.0}}, 0.0, 0.0};
    s.T_world_table = pose(0.85, 0.0, 0.0);
    s.people.push_back({1, {{{2.5, -3.0}, {2.5, 3.0}}, 1.0, 1.0}, 0.055});
    s.people.push_back({2, {{{3.0, 3.0}, {3.0, -3.0}}, 1.0, 1.0}, 0.05});
    s.partner_id = 1;
    s.obstacles = disks;
    s.walls = room(-2.0, -3.6, 5.5, 4.1);
    out.push_back(s);
  }
  return out;
}

}  // namespace cocarry::people::synth

namespace cocarry::people::synth {

std::vector<int> match_people(const std::vector<PersonTruth>& people, const std::vector<PersonTrack>& tracks,
                              double max_distance_m) {
  std::vector<int> match(people.size(), -1);
  std::vector<char> used(tracks.size(), 0);
  for (;;) {
    double best = max_distance_m;
    int bi = -1, bj = -1;
    for (std::size_t i = 0; i < people.size(); ++i) {
      if (match[i] >= 0) continue;
      for (std::size_t j = 0; j < tracks.size(); ++j) {
        if (used[j] || !tracks[j].confirmed) continue;
        const double d = (people[i].position_m - tracks[j].position_m).norm();
        if (d < best) best = d, bi = static_cast<int>(i), bj = static_cast<int>(j);
      }
    }
    if (bi < 0) break;
    match[bi] = tracks[bj].id;
    used[bj] = 1;
  }
  return match;
}

}  // namespace cocarry::people::synth
