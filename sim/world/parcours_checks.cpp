// Geometric checks of a parsed parcours (check_parcours_geometry in parcours.hpp): a
// layout that no partner could carry through is rejected at load time with the field
// named, instead of failing minutes into a trial with a misleading reason.
#include <sstream>
#include <string>
#include <vector>

#include "core/kinematics/robot_model.hpp"
#include "sim/world/geometry2d.hpp"
#include "sim/world/parcours.hpp"
#include "sim/world/table.hpp"
#include "sim/world/world.hpp"

namespace cocarry::sim {
namespace {

[[noreturn]] void reject(const std::string& field, const std::string& what) {
  throw ParcoursError(field, what);
}

std::string metres(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v << " m";
  return os.str();
}

std::string at(const Eigen::Vector2d& p) {
  std::ostringstream os;
  os.precision(3);
  os << "(" << p.x() << ", " << p.y() << ")";
  return os.str();
}

Box2 footprint(const Pose2& pose, double length_m, double width_m) {
  return {{pose.x_m, pose.y_m}, pose.yaw_rad, 0.5 * length_m, 0.5 * width_m};
}

// The first wall or obstacle a box overlaps, as "wall 3" / "obstacle 0"; empty if none.
std::string box_overlap(const Parcours& p, const Box2& box) {
  for (std::size_t i = 0; i < p.walls.size(); ++i)
    if (segment_box_distance(box, p.walls[i].a_m, p.walls[i].b_m) < 0.5 * p.walls[i].thickness_m)
      return "wall " + std::to_string(i);
  for (std::size_t i = 0; i < p.obstacles.size(); ++i)
    if (point_box_distance(box, to_box(box, p.obstacles[i].center_m)) < p.obstacles[i].radius_m)
      return "obstacle " + std::to_string(i);
  return {};
}

std::string disk_overlap(const Parcours& p, const Eigen::Vector2d& c, double r) {
  for (std::size_t i = 0; i < p.walls.size(); ++i)
    if (point_segment_distance(c, p.walls[i].a_m, p.walls[i].b_m) < 0.5 * p.walls[i].thickness_m + r)
      return "wall " + std::to_string(i);
  for (std::size_t i = 0; i < p.obstacles.size(); ++i)
    if ((c - p.obstacles[i].center_m).norm() < p.obstacles[i].radius_m + r)
      return "obstacle " + std::to_string(i);
  return {};
}

// Closed chains of walls (a polygon with "closed": true, or from/to walls listed end to
// start): the rooms and closed pillars of the layout, as vertex lists with the index
// range of their walls.
struct Loop {
  std::vector<Eigen::Vector2d> polygon;
  std::size_t first = 0, last = 0;
};

std::vector<Loop> closed_loops(const std::vector<Wall>& walls) {
  std::vector<Loop> loops;
  std::size_t start = 0;
  for (std::size_t i = 0; i < walls.size(); ++i) {
    const bool chain_ends = i + 1 == walls.size() || (walls[i + 1].a_m - walls[i].b_m).norm() > 1e-9;
    if (!chain_ends) continue;
    if (i > start + 1 && (walls[i].b_m - walls[start].a_m).norm() < 1e-9) {
      Loop loop;
      for (std::size_t k = start; k <= i; ++k) loop.polygon.push_back(walls[k].a_m);
      loop.first = start;
      loop.last = i;
      loops.push_back(std::move(loop));
    }
    start = i + 1;
  }
  return loops;
}

}  // namespace

void check_parcours_geometry(const Parcours& p) {
  const BaseGeometry base;  // the robot's footprint (its URDF's base box)
  const WorldParams world;  // the guide's footprint radius
  const double human_r = world.human_radius_m;
  const TableDescription& table = p.table;

  if (const std::string hit = box_overlap(p, footprint(p.robot_start, base.length_m, base.width_m));
      !hit.empty())
    reject("parcours.robot_start", "the robot's base (" + metres(base.length_m) + " x " +
                                       metres(base.width_m) + ") at " +
                                       at({p.robot_start.x_m, p.robot_start.y_m}) + " overlaps " + hit);
  if (const std::string hit = box_overlap(p, footprint(p.table_start, table.length_m, table.width_m));
      !hit.empty())
    reject("parcours.table_start",
           "the table at " + at({p.table_start.x_m, p.table_start.y_m}) + " overlaps " + hit);
  if (const std::string hit = disk_overlap(p, {p.human_start.x_m, p.human_start.y_m}, human_r); !hit.empty())
    reject("parcours.human_start", "the human (r " + metres(human_r) + ") at " +
                                       at({p.human_start.x_m, p.human_start.y_m}) + " overlaps " + hit);
  {
    // The guide takes their place in front of the table's +x end, whatever human_start says.
    const double reach = nominal_grasp_points(table_params(table)).human[0].x() + kGuideStandoff_m;
    const Eigen::Vector2d place(p.table_start.x_m + reach * std::cos(p.table_start.yaw_rad),
                                p.table_start.y_m + reach * std::sin(p.table_start.yaw_rad));
    if (const std::string hit = disk_overlap(p, place, human_r); !hit.empty())
      reject("parcours.table_start",
             "the guide's place at the table's end " + at(place) + " overlaps " + hit);
  }
  if (const std::string hit = box_overlap(p, footprint(p.goal.table, table.length_m, table.width_m));
      !hit.empty())
    reject("parcours.goal.table",
           "the table at the goal " + at({p.goal.table.x_m, p.goal.table.y_m}) + " overlaps " + hit);
  {
    const Eigen::Vector2d start(p.table_start.x_m, p.table_start.y_m),
        goal(p.goal.table.x_m, p.goal.table.y_m);
    for (const Loop& loop : closed_loops(p.walls)) {
      const bool start_in = point_in_polygon(start, loop.polygon),
                 goal_in = point_in_polygon(goal, loop.polygon);
      if (start_in == goal_in) continue;
      const std::string walls = "walls " + std::to_string(loop.first) + "-" + std::to_string(loop.last);
      reject("parcours.goal.table",
             start_in ? "outside the room: " + walls + " enclose the table start " + at(start) +
                            " but not the goal " + at(goal)
                      : "inside closed " + walls + ", which do not enclose the table start");
    }
  }
  for (std::size_t i = 0; i < p.gates.size(); ++i)
    if (p.gates[i].width_m < table.width_m)
      reject("parcours.gates[" + std::to_string(i) + "].between", "free width " + metres(p.gates[i].width_m) +
                                                                      " is narrower than the table (" +
                                                                      metres(table.width_m) + ")");
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    const Waypoint& w = p.waypoints[i];
    const double off = point_polyline_distance(w.position_m, p.route_m);
    if (off > w.radius_m)
      reject("parcours.waypoints[" + std::to_string(i) + "]",
             "off the route: " + metres(off) + " from it, beyond its radius " + metres(w.radius_m) +
                 " (the table centre never reaches it)");
  }
}

}  // namespace cocarry::sim
