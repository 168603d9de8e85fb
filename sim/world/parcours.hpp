#pragma once
// A parcours: the floor plan of one carry trial (walls, obstacle disks, gates), the
// route the human guide leads along, the waypoints and goal that scoring measures, and
// the start poses of table, robot and human. Read from JSON (schema in
// sim/parcours/README.md); every field is validated at load time and an error names the
// offending field and value, e.g. `parcours.obstacles[2].radius: must be > 0, got -1`.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/world/table_description.hpp"

namespace cocarry::sim {

// Thrown for malformed or invalid parcours descriptions (configuration time only).
class ParcoursError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  // An error of one value: what() is "field: reason"; field is its JSON path
  // ("parcours.obstacles[2].radius_m").
  ParcoursError(std::string field, std::string reason)
      : std::runtime_error(field + ": " + reason), field_(std::move(field)), reason_(std::move(reason)) {}
  const std::string& field() const { return field_; }    // empty when no one value is at fault
  const std::string& reason() const { return reason_; }  // what() without the field

 private:
  std::string field_;
  std::string reason_;
};

// Planar pose on the floor: position in metres, yaw in radians (counter-clockwise).
struct Pose2 {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

struct Wall {
  Eigen::Vector2d a_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d b_m = Eigen::Vector2d::Zero();
  double thickness_m = 0.1;
  double height_m = 1.0;
};

struct Obstacle {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.2;
  double height_m = 0.8;
};

// A gate: the opening between two obstacles (indices into obstacles); informational
// (drawn, reported), its width is the free distance between the two disks.
struct Gate {
  std::string name;
  int obstacle_a = 0, obstacle_b = 0;
  double width_m = 0;  // computed at load time
};

// A measurement point: reached when the table centre comes within radius_m.
struct Waypoint {
  std::string name;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
  double radius_m = 0.5;
};

struct Goal {
  Pose2 table;               // table centre and yaw when lowered at the goal
  double tolerance_m = 0.2;  // every leg within this distance of its goal position
};

// Someone who walks by during the trial, not part of the carry: along a polyline at a
// constant speed from start_s on. They are in the world only while walking (they step in
// at the first point and leave at the last), are seen by the sensors like the guide and
// are counted in ground truth; contacts with the robot or the table are scored as
// collisions, otherwise they collide with nothing.
struct PasserBy {
  std::string name;
  std::vector<Eigen::Vector2d> path_m;  // >= 2 points, world frame
  double speed_m_s = 1.0;
  double start_s = 0;  // sim time of the first step
};

// The guide may arrive late (the RoboCup demo: the robot waits until its partner
// appears): from at_s on they walk straight from from_m to their place at the table's
// +x end, and are not in the world before at_s. at_s = 0: standing there from the start.
struct HumanArrival {
  double at_s = 0;
  Eigen::Vector2d from_m = Eigen::Vector2d::Zero();
  double speed_m_s = 1.0;
};

struct Parcours {
  std::string name;
  std::string description;
  std::vector<Wall> walls;
  std::vector<Obstacle> obstacles;
  std::vector<Gate> gates;
  std::vector<Waypoint> waypoints;
  // Route of the table centre that the human leads along, from the table start to the
  // goal (start and goal included). The human turns the table in place at each vertex.
  std::vector<Eigen::Vector2d> route_m;
  Goal goal;
  Pose2 table_start;
  Pose2 robot_start;
  Pose2 human_start;
  double human_speed_m_s = 0.35;                       // cruise speed of the table centre along the route
  double human_turn_rate_rad_s = 20.0 * M_PI / 180.0;  // yaw rate when turning in place
  HumanArrival human_arrival;
  std::vector<PasserBy> passers_by;
  TableDescription table;  // the table to carry (default: the paper's)
};

// Size limits, checked while reading, before anything is built from the document: a
// parcours describes a room, and the world's cost grows with its walls and people (each
// wall is in every collision query and sensor scene). Generous for a room (the shipped
// parcours have 4 walls, 3 obstacles, 2 waypoints); README "Hardening" has the memory a
// trial takes at the wall limit.
struct ParcoursLimits {
  static constexpr std::size_t kMaxWalls = 1000;          // wall segments, polygon edges included
  static constexpr std::size_t kMaxPolygonPoints = 1000;  // per polygon wall
  static constexpr std::size_t kMaxObstacles = 200;
  static constexpr std::size_t kMaxGates = 200;
  static constexpr std::size_t kMaxWaypoints = 100;
  static constexpr std::size_t kMaxRoutePoints = 500;
  static constexpr std::size_t kMaxPassersBy = 20;
  static constexpr std::size_t kMaxPathPoints = 500;  // per passer-by
  static constexpr int kMaxDepth = 16;                // nesting of arrays and objects (5 needed)
};

// Parses and validates, including the geometric checks of check_parcours_geometry;
// `source` names the input in error messages. Throws ParcoursError (also for a document
// beyond ParcoursLimits, naming the limit).
Parcours parse_parcours(std::string_view json_text, std::string_view source = "parcours");

// Rejects what would make a trial fail for the layout's sake rather than the robot's: a
// start pose of the robot, the table or the human overlapping a wall or an obstacle, a
// goal inside a wall or outside the room the table starts in, a gate narrower than the
// table, a waypoint the route does not pass. Throws ParcoursError naming the field, e.g.
// `parcours.gates[0].between: free width 0.5 m is narrower than the table (0.6 m)`.
void check_parcours_geometry(const Parcours& parcours);

// Reads a file and parses it. Throws ParcoursError (also when the file is unreadable).
Parcours load_parcours_file(const std::filesystem::path& path);

// Shipped parcours compiled into the binary ("parcours1", "parcours2").
std::vector<std::string> builtin_parcours_names();
// The compiled-in JSON text; throws ParcoursError for an unknown name.
std::string_view builtin_parcours_json(std::string_view name);
Parcours load_builtin_parcours(std::string_view name);

// A built-in name, or else a path to a JSON file.
Parcours load_parcours(std::string_view name_or_path);

// Goal positions of the four legs (order -x-y, -x+y, +x-y, +x+y in the table frame) for
// a table of the given size whose legs sit at leg_inset_m from the top's corners.
std::array<Eigen::Vector2d, 4> table_leg_positions(const Pose2& table, double length_m, double width_m,
                                                   double leg_inset_m);

}  // namespace cocarry::sim
