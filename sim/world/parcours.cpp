#include "sim/world/parcours.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "sim/world/builtin_parcours.hpp"

namespace cocarry::sim {
namespace {

using Json = nlohmann::json;

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw ParcoursError(path, what); }

std::string show(const Json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string show(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// Field access with the JSON path kept for error messages.
class Node {
 public:
  Node(const Json& j, std::string path) : j_(j), path_(std::move(path)) {}
  const std::string& path() const { return path_; }
  const Json& json() const { return j_; }

  void expect_object(std::initializer_list<const char*> allowed) const {
    if (!j_.is_object()) fail(path_, "must be an object, got " + show(j_));
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!ok.count(it.key())) fail(path_ + "." + it.key(), "unknown field");
  }
  bool has(const char* key) const { return j_.contains(key); }
  Node at(const char* key) const {
    if (!j_.contains(key)) fail(path_ + "." + key, "missing required field");
    return Node(j_.at(key), path_ + "." + key);
  }
  Node at(std::size_t i) const { return Node(j_.at(i), path_ + "[" + std::to_string(i) + "]"); }
  std::size_t array_size() const {
    if (!j_.is_array()) fail(path_, "must be an array, got " + show(j_));
    return j_.size();
  }
  // array_size(), refused beyond `limit` entries (ParcoursLimits).
  std::size_t array_size(std::size_t limit) const {
    const std::size_t n = array_size();
    if (n > limit)
      fail(path_, "has " + std::to_string(n) + " entries, more than the limit of " + std::to_string(limit));
    return n;
  }
  double number() const {
    if (!j_.is_number()) fail(path_, "must be a number, got " + show(j_));
    const double v = j_.get<double>();
    if (!std::isfinite(v)) fail(path_, "must be finite, got " + show(v));
    return v;
  }
  double positive() const {
    const double v = number();
    if (!(v > 0)) fail(path_, "must be > 0, got " + show(v));
    return v;
  }
  int index() const {
    if (!j_.is_number_integer()) fail(path_, "must be an integer, got " + show(j_));
    return j_.get<int>();
  }
  std::string string() const {
    if (!j_.is_string()) fail(path_, "must be a string, got " + show(j_));
    return j_.get<std::string>();
  }
  Eigen::Vector2d point() const {
    if (!j_.is_array() || j_.size() != 2) fail(path_, "must be a point [x, y] in metres, got " + show(j_));
    return {at(std::size_t{0}).number(), at(std::size_t{1}).number()};
  }
  double number_or(const char* key, double fallback) const { return has(key) ? at(key).number() : fallback; }
  double positive_or(const char* key, double fallback) const {
    return has(key) ? at(key).positive() : fallback;
  }
  double non_negative_or(const char* key, double fallback) const {
    if (!has(key)) return fallback;
    const double v = at(key).number();
    if (v < 0) fail(path_ + "." + key, "must be >= 0, got " + show(v));
    return v;
  }

 private:
  const Json& j_;
  std::string path_;
};

constexpr double kDegToRad = M_PI / 180.0;

Pose2 read_pose(const Node& n) {
  n.expect_object({"x", "y", "yaw_deg"});
  return {n.at("x").number(), n.at("y").number(), n.number_or("yaw_deg", 0.0) * kDegToRad};
}

void read_walls(const Node& n, Parcours& p) {
  const std::size_t count = n.array_size(ParcoursLimits::kMaxWalls);
  // Polygon edges count as walls: the total is checked before the segments are made.
  std::size_t segments = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const Node w = n.at(i);
    w.expect_object({"from", "to", "polygon", "closed", "thickness", "height"});
    const double thickness = w.positive_or("thickness", 0.1);
    const double height = w.positive_or("height", 1.0);
    std::vector<Eigen::Vector2d> pts;
    if (w.has("polygon")) {
      if (w.has("from") || w.has("to")) fail(w.path(), "give either from/to or polygon, not both");
      const Node poly = w.at("polygon");
      const std::size_t m = poly.array_size(ParcoursLimits::kMaxPolygonPoints);
      if (m < 2) fail(poly.path(), "must have at least 2 points, got " + std::to_string(m));
      for (std::size_t k = 0; k < m; ++k) pts.push_back(poly.at(k).point());
      bool closed = false;
      if (w.has("closed")) {
        if (!w.at("closed").json().is_boolean()) fail(w.path() + ".closed", "must be true or false");
        closed = w.at("closed").json().get<bool>();
      }
      if (closed) pts.push_back(pts.front());
    } else {
      pts = {w.at("from").point(), w.at("to").point()};
    }
    segments += pts.size() - 1;
    if (segments > ParcoursLimits::kMaxWalls)
      fail(n.path(), "has more than the limit of " + std::to_string(ParcoursLimits::kMaxWalls) +
                         " wall segments (polygon edges included)");
    for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
      if ((pts[k + 1] - pts[k]).norm() < 1e-6)
        fail(w.path(), "has a zero-length segment at point " + std::to_string(k));
      p.walls.push_back({pts[k], pts[k + 1], thickness, height});
    }
  }
}

constexpr double kMaxWalkingSpeed_m_s = 2.5;

double walking_speed(const Node& n, const char* key) {
  const double v = n.positive_or(key, 1.0);
  if (v > kMaxWalkingSpeed_m_s)
    fail(n.path() + "." + key, "must be <= " + show(kMaxWalkingSpeed_m_s) + " m/s, got " + show(v));
  return v;
}

void read_passers_by(const Node& n, Parcours& p) {
  const std::size_t count = n.array_size(ParcoursLimits::kMaxPassersBy);
  for (std::size_t i = 0; i < count; ++i) {
    const Node w = n.at(i);
    w.expect_object({"name", "path", "speed", "start_s"});
    PasserBy b;
    b.name = w.has("name") ? w.at("name").string() : "passer-by " + std::to_string(i + 1);
    const Node path = w.at("path");
    const std::size_t m = path.array_size(ParcoursLimits::kMaxPathPoints);
    if (m < 2) fail(path.path(), "must have at least 2 points, got " + std::to_string(m));
    for (std::size_t k = 0; k < m; ++k) {
      b.path_m.push_back(path.at(k).point());
      if (k > 0 && (b.path_m[k] - b.path_m[k - 1]).norm() < 1e-6)
        fail(path.path() + "[" + std::to_string(k) + "]", "repeats the previous point");
    }
    b.speed_m_s = walking_speed(w, "speed");
    b.start_s = w.non_negative_or("start_s", 0.0);
    p.passers_by.push_back(std::move(b));
  }
}

// Ranges the simulated robot can grasp and carry: its hands hold the top 0.2 m either
// side of the centre line, its trunk reaches tops from about 0.4 m to 1.1 m.
TableDescription read_table(const Node& n) {
  n.expect_object({"length_m", "width_m", "height_m", "top_thickness_m", "mass_kg", "legs", "top"});
  TableDescription t;
  auto within = [&](const char* key, double fallback, double lo, double hi) {
    if (!n.has(key)) return fallback;
    const double v = n.at(key).number();
    if (!(v >= lo && v <= hi))
      fail(n.path() + "." + key, "must be in [" + show(lo) + ", " + show(hi) + "], got " + show(v));
    return v;
  };
  t.length_m = within("length_m", t.length_m, 0.6, 2.5);
  t.width_m = within("width_m", t.width_m, 0.45, 1.2);
  t.height_m = within("height_m", t.height_m, 0.4, 1.1);
  t.top_thickness_m = within("top_thickness_m", t.top_thickness_m, 0.01, 0.08);
  t.mass_kg = within("mass_kg", t.mass_kg, 1.0, 40.0);
  if (n.has("legs")) {
    const std::string legs = n.at("legs").string();
    if (legs == "corners")
      t.legs = TableLegs::corners;
    else if (legs == "inset")
      t.legs = TableLegs::inset;
    else
      fail(n.path() + ".legs", "must be \"corners\" or \"inset\", got " + show(Json(legs)));
  }
  if (n.has("top")) {
    const Node top = n.at("top");
    top.expect_object({"colour", "texture"});
    if (top.has("colour")) {
      const Node c = top.at("colour");
      if (c.array_size() != 3) fail(c.path(), "must be [r, g, b] with 0..255 each, got " + show(c.json()));
      for (std::size_t k = 0; k < 3; ++k) {
        const Node v = c.at(k);
        const int x = v.index();
        if (x < 0 || x > 255) fail(v.path(), "must be in 0..255, got " + std::to_string(x));
        t.top.colour[k] = static_cast<std::uint8_t>(x);
      }
    }
    if (top.has("texture")) {
      const std::string tx = top.at("texture").string();
      if (tx == "mosaic")
        t.top.texture = TableTexture::mosaic;
      else if (tx == "wood")
        t.top.texture = TableTexture::wood;
      else if (tx == "plain")
        t.top.texture = TableTexture::plain;
      else
        fail(top.path() + ".texture", "must be \"mosaic\", \"wood\" or \"plain\", got " + show(Json(tx)));
    }
  }
  return t;
}

Parcours parse(const Json& root) {
  Parcours p;
  const Node n(root, "parcours");
  n.expect_object({"name", "description", "walls", "obstacles", "gates", "waypoints", "route", "goal",
                   "table_start", "robot_start", "human_start", "human", "passers_by", "table"});
  p.name = n.at("name").string();
  if (p.name.empty()) fail("parcours.name", "must not be empty");
  if (n.has("description")) p.description = n.at("description").string();
  if (n.has("walls")) read_walls(n.at("walls"), p);

  if (n.has("obstacles")) {
    const Node obs = n.at("obstacles");
    for (std::size_t i = 0; i < obs.array_size(ParcoursLimits::kMaxObstacles); ++i) {
      const Node o = obs.at(i);
      o.expect_object({"x", "y", "radius", "height"});
      p.obstacles.push_back({{o.at("x").number(), o.at("y").number()},
                             o.at("radius").positive(),
                             o.positive_or("height", 0.8)});
    }
  }
  if (n.has("gates")) {
    const Node gates = n.at("gates");
    for (std::size_t i = 0; i < gates.array_size(ParcoursLimits::kMaxGates); ++i) {
      const Node g = gates.at(i);
      g.expect_object({"name", "between"});
      const Node between = g.at("between");
      if (between.array_size() != 2) fail(between.path(), "must list two obstacle indices");
      Gate gate;
      gate.name = g.has("name") ? g.at("name").string() : "gate " + std::to_string(i + 1);
      gate.obstacle_a = between.at(std::size_t{0}).index();
      gate.obstacle_b = between.at(std::size_t{1}).index();
      const int n_obs = static_cast<int>(p.obstacles.size());
      for (int k : {0, 1}) {
        const int idx = k == 0 ? gate.obstacle_a : gate.obstacle_b;
        if (idx < 0 || idx >= n_obs)
          fail(between.path() + "[" + std::to_string(k) + "]", "must index parcours.obstacles (0.." +
                                                                   std::to_string(n_obs - 1) + "), got " +
                                                                   std::to_string(idx));
      }
      if (gate.obstacle_a == gate.obstacle_b) fail(between.path(), "must name two different obstacles");
      const Obstacle& a = p.obstacles[gate.obstacle_a];
      const Obstacle& b = p.obstacles[gate.obstacle_b];
      gate.width_m = (a.center_m - b.center_m).norm() - a.radius_m - b.radius_m;
      if (!(gate.width_m > 0)) fail(between.path(), "obstacles overlap, gate width " + show(gate.width_m));
      p.gates.push_back(gate);
    }
  }
  {
    const Node wps = n.at("waypoints");
    for (std::size_t i = 0; i < wps.array_size(ParcoursLimits::kMaxWaypoints); ++i) {
      const Node w = wps.at(i);
      w.expect_object({"name", "x", "y", "radius"});
      Waypoint wp;
      wp.name = w.has("name") ? w.at("name").string() : "waypoint " + std::to_string(i + 1);
      wp.position_m = {w.at("x").number(), w.at("y").number()};
      wp.radius_m = w.positive_or("radius", 0.5);
      p.waypoints.push_back(wp);
    }
  }
  {
    const Node g = n.at("goal");
    g.expect_object({"table", "tolerance"});
    p.goal.table = read_pose(g.at("table"));
    p.goal.tolerance_m = g.positive_or("tolerance", 0.2);
  }
  p.table_start = read_pose(n.at("table_start"));
  p.robot_start = read_pose(n.at("robot_start"));
  p.human_start = read_pose(n.at("human_start"));
  if (n.has("human")) {
    const Node h = n.at("human");
    h.expect_object({"speed", "turn_rate_deg_s", "arrive_s", "arrive_from", "arrive_speed"});
    p.human_speed_m_s = h.positive_or("speed", p.human_speed_m_s);
    if (p.human_speed_m_s > 2.0)
      fail(h.path() + ".speed", "must be <= 2 m/s, got " + show(p.human_speed_m_s));
    p.human_turn_rate_rad_s =
        h.positive_or("turn_rate_deg_s", p.human_turn_rate_rad_s / kDegToRad) * kDegToRad;
    HumanArrival& a = p.human_arrival;
    a.at_s = h.non_negative_or("arrive_s", 0.0);
    if (a.at_s > 0) {
      a.from_m = h.at("arrive_from").point();
      a.speed_m_s = walking_speed(h, "arrive_speed");
    } else if (h.has("arrive_from") || h.has("arrive_speed")) {
      fail(h.path() + ".arrive_s", "must be > 0 when arrive_from or arrive_speed is given");
    }
  }
  if (n.has("passers_by")) read_passers_by(n.at("passers_by"), p);
  if (n.has("table")) p.table = read_table(n.at("table"));

  // Route: explicit via points, or straight through the waypoints. Start and goal are
  // always the table's start and goal positions.
  p.route_m.push_back({p.table_start.x_m, p.table_start.y_m});
  if (n.has("route")) {
    const Node r = n.at("route");
    for (std::size_t i = 0; i < r.array_size(ParcoursLimits::kMaxRoutePoints); ++i)
      p.route_m.push_back(r.at(i).point());
  } else {
    for (const Waypoint& w : p.waypoints) p.route_m.push_back(w.position_m);
  }
  p.route_m.push_back({p.goal.table.x_m, p.goal.table.y_m});
  // Drop repeated points so every route segment has a direction.
  std::vector<Eigen::Vector2d> route;
  for (const auto& q : p.route_m)
    if (route.empty() || (q - route.back()).norm() > 1e-6) route.push_back(q);
  p.route_m = route;
  if (p.route_m.size() < 2) fail("parcours.goal.table", "must differ from parcours.table_start");
  check_parcours_geometry(p);
  return p;
}

}  // namespace

Parcours parse_parcours(std::string_view json_text, std::string_view source) {
  Json root;
  // Nesting is bounded while parsing: show() and nlohmann's copies recurse per level.
  const Json::parser_callback_t bounded = [&source](int depth, Json::parse_event_t event, Json&) {
    if ((event == Json::parse_event_t::object_start || event == Json::parse_event_t::array_start) &&
        depth >= ParcoursLimits::kMaxDepth)
      throw ParcoursError(std::string(source) + ": nested deeper than the limit of " +
                          std::to_string(ParcoursLimits::kMaxDepth) + " levels");
    return true;
  };
  try {
    root = Json::parse(json_text.begin(), json_text.end(), bounded);
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for a number like 1e400
    throw ParcoursError(std::string(source) + ": not valid JSON: " + e.what());
  }
  try {
    return parse(root);
  } catch (const Json::exception& e) {
    throw ParcoursError(std::string(source) + ": " + e.what());
  }
}

Parcours load_parcours_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParcoursError("cannot read parcours file '" + path.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_parcours(ss.str(), path.string());
}

std::vector<std::string> builtin_parcours_names() {
  std::vector<std::string> names;
  for (const auto& entry : kBuiltinParcours) names.emplace_back(entry.name);
  return names;
}

std::string_view builtin_parcours_json(std::string_view name) {
  for (const auto& entry : kBuiltinParcours)
    if (entry.name == name) return entry.json;
  std::string known;
  for (const auto& entry : kBuiltinParcours) known += (known.empty() ? "" : ", ") + std::string(entry.name);
  throw ParcoursError("unknown parcours '" + std::string(name) + "' (built in: " + known + ")");
}

Parcours load_builtin_parcours(std::string_view name) {
  return parse_parcours(builtin_parcours_json(name), std::string(name));
}

Parcours load_parcours(std::string_view name_or_path) {
  for (const auto& entry : kBuiltinParcours)
    if (entry.name == name_or_path) return load_builtin_parcours(name_or_path);
  return load_parcours_file(std::filesystem::path(std::string(name_or_path)));
}

std::array<Eigen::Vector2d, 4> table_leg_positions(const Pose2& table, double length_m, double width_m,
                                                   double leg_inset_m) {
  const double hx = 0.5 * length_m - leg_inset_m, hy = 0.5 * width_m - leg_inset_m;
  const double c = std::cos(table.yaw_rad), s = std::sin(table.yaw_rad);
  std::array<Eigen::Vector2d, 4> legs;
  const double sx[4] = {-1, -1, 1, 1}, sy[4] = {-1, 1, -1, 1};
  for (int i = 0; i < 4; ++i) {
    const double lx = sx[i] * hx, ly = sy[i] * hy;
    legs[i] = {table.x_m + c * lx - s * ly, table.y_m + s * lx + c * ly};
  }
  return legs;
}

}  // namespace cocarry::sim
