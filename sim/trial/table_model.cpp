// The table model: learned from rendered views of the training room with the marker
// beside the table (see table_model.hpp), stored in a file, cached by its owner.

#include "sim/trial/table_model.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <system_error>

#include "core/perception/model_learning.hpp"
#include "core/perception/surfel_tracker.hpp"
#include "hw/robot/urdf_loader.hpp"
#include "sim/sensors/demo_world.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/world_scene.hpp"
#include "sim/world/world.hpp"

namespace cocarry::sim {
namespace {

Parcours training_room(const TableDescription& table) {
  Parcours p;
  p.table = table;
  p.name = "training";
  p.route_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)};
  p.goal.table = {1, 0, 0};
  p.table_start = {0, 0, 0};
  p.robot_start = {-3, 0, 0};
  p.human_start = {3, 0, 0};
  return p;
}

Eigen::Isometry3d planar(const Eigen::Vector2d& xy, double yaw_rad) {
  return Eigen::Translation3d(xy.x(), xy.y(), 0) * Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ());
}

double rotation_angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

void check(const TableModelLearningParams& p) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("table model learning: " + what); };
  if (p.views < 1 || p.views > 64) bad("views must be in [1, 64], got " + std::to_string(p.views));
  if (p.features_per_view < 1) bad("features_per_view must be >= 1");
  if (p.distances_m.empty() || p.heights_m.empty()) bad("distances_m and heights_m must not be empty");
  for (double d : p.distances_m)
    if (!(d > 0.8 && d < 4.0)) bad("distances_m must be in (0.8, 4) m, got " + std::to_string(d));
  for (double h : p.heights_m)
    if (!(h > 0.8 && h < 2.5)) bad("heights_m must be in (0.8, 2.5) m, got " + std::to_string(h));
  if (!(p.marker_square_m > 0.005 && p.marker_square_m < 0.5))
    bad("marker_square_m must be in (0.005, 0.5) m, got " + std::to_string(p.marker_square_m));
}

}  // namespace

TableModelLearning learn_table_model(const hw::RobotDescription& robot,
                                     const TableModelLearningParams& params) {
  check(params);
  const Parcours room = training_room(params.table);
  World world(room, robot, WorldParams{});
  WorldGroundTruth truth = world.ground_truth();
  // Only the table, the marker and the floor: the robot and the human are elsewhere.
  truth.robot.links.clear();
  truth.human.parts.clear();
  const TableGroundTruth& t = truth.table;
  const TableDescription& table = params.table;
  // The marker, the views and their target keep the place relative to the table's -x end
  // that they have for the 1 m table they were chosen for.
  const Eigen::Vector2d shift_m(-0.5 * (table.length_m - 1.0), 0.0);
  // The table frame sits on the top's upper face; the marker lies on the floor below.
  const Eigen::Isometry3d T_world_table = t.T_world_table;
  const Eigen::Isometry3d T_table_floor = Eigen::Isometry3d(Eigen::Translation3d(0, 0, -table.height_m));
  const Eigen::Isometry3d T_world_marker =
      T_world_table * T_table_floor * planar(params.marker_origin_table_m + shift_m, params.marker_yaw_rad);
  WorldSceneParams scene_params;
  scene_params.T_world_marker = T_world_marker;
  scene_params.marker.square_m = static_cast<float>(params.marker_square_m);
  WorldScene scene(truth, scene_params);

  // The training setup, known like the hull the paper's user draws: the table's
  // footprint (3 cm margin) in the board frame, the height range from just above the
  // floor to just above the top, and the table frame in the board frame.
  ModelLearningParams learning;
  learning.board.square_m = params.marker_square_m;
  learning.map = SurfelTrackerParams{}.scene_map;  // the tracker needs the model's resolutions
  learning.max_features_per_view = params.features_per_view;
  const Eigen::Isometry3d T_board_table = T_world_marker.inverse() * T_world_table;
  learning.T_board_object = T_board_table;
  const double hx = 0.5 * table.length_m + 0.03, hy = 0.5 * table.width_m + 0.03;
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(-hx, -hy), Eigen::Vector2d(hx, -hy),
                                   Eigen::Vector2d(hx, hy), Eigen::Vector2d(-hx, hy)})
    learning.hull_board_m.push_back((T_board_table * Eigen::Vector3d(c.x(), c.y(), 0)).head<2>());
  learning.min_height_m = 0.02;
  learning.max_height_m = table.height_m + 0.03;
  ModelLearner learner(learning);

  RgbdRendererParams render;
  render.kinect.width = 640;
  render.kinect.height = 480;
  render.threads = 1;
  render.seed = params.seed;
  RgbdRenderer renderer(render);
  // The same views at the robot's camera resolutions, for features only.
  std::vector<std::unique_ptr<RgbdRenderer>> feature_renderers;
  for (int width : {320, 160}) {
    RgbdRendererParams r = render;
    r.kinect.width = width;
    r.kinect.height = width * 3 / 4;
    feature_renderers.push_back(std::make_unique<RgbdRenderer>(r));
  }

  TableModelLearning out;
  RgbdFrame frame, small;
  int found = 0;
  for (int k = 0; k < params.views; ++k) {
    if (params.cancel && params.cancel->load()) throw std::runtime_error("table model learning: canceled");
    // Views on an arc around the marker's end of the table, alternating in height and
    // distance as the robot's head sees the table.
    const double f = params.views > 1 ? static_cast<double>(k) / (params.views - 1) : 0.5;
    const double angle = params.arc_from_rad + f * (params.arc_to_rad - params.arc_from_rad);
    const std::size_t nd = params.distances_m.size(), nh = params.heights_m.size();
    const double distance_m = params.distances_m[static_cast<std::size_t>(k) % nd];
    const double height_m = params.heights_m[(static_cast<std::size_t>(k) / nd) % nh];
    const Eigen::Vector3d eye =
        T_world_table * Eigen::Vector3d(shift_m.x() + distance_m * std::cos(angle),
                                        distance_m * std::sin(angle), height_m - table.height_m);
    const Eigen::Vector3d target =
        T_world_table * (params.view_target_table_m + Eigen::Vector3d(shift_m.x(), 0, 0));
    const Eigen::Isometry3d T_world_camera = look_at(eye, target);
    renderer.render(scene.scene(), T_world_camera, 0.0, static_cast<std::uint64_t>(k), frame);
    TrainingViewReport report;
    const LearnedView view = learner.add_view(frame);
    report.board_found = view.board_found;
    if (view.board_found) {
      ++found;
      const Eigen::Isometry3d T_camera_board_true = T_world_camera.inverse() * T_world_marker;
      const Eigen::Isometry3d E = T_camera_board_true.inverse() * view.T_camera_board;
      report.position_error_m =
          (view.T_camera_board.inverse().translation() - T_camera_board_true.inverse().translation()).norm();
      report.angle_error_rad = rotation_angle(E.linear());
      const Eigen::Isometry3d T_true_est_table =
          (T_camera_board_true * T_board_table).inverse() * view.T_camera_board * T_board_table;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1 ? 0.5 : -0.5) * t.length_m, (c & 2 ? 0.5 : -0.5) * t.width_m,
                                     c & 4 ? 0.0 : -t.height_m);
        report.table_error_m = std::max(report.table_error_m, (T_true_est_table * corner - corner).norm());
      }
      report.object_points = view.object_points;
      report.features = view.features;
      for (const auto& r : feature_renderers) {
        r->render(scene.scene(), T_world_camera, 0.0, static_cast<std::uint64_t>(k), small);
        report.features += learner.add_features(small, view.T_camera_board).features;
      }
    }
    out.views.push_back(report);
  }
  if (found < 3)
    throw std::runtime_error("table model learning: the marker was found in only " + std::to_string(found) +
                             " of " + std::to_string(params.views) + " views");
  out.model = learner.finish();
  return out;
}

void save_table_model(const ObjectModel& model, const std::string& path) {
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    const fs::path dir = fs::path(path).parent_path();
    if (!dir.empty()) fs::create_directories(dir);
    save_object_model(model, tmp);
    fs::rename(tmp, path);
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot save table model " + path + ": " + e.code().message());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

ObjectModel load_or_learn_table_model(const hw::RobotDescription& robot, const std::string& path,
                                      TableModelSource* source, const std::atomic<bool>* cancel,
                                      const TableDescription& table) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  TableModelSource s;
  s.file = path;
  ObjectModel model;
  std::error_code ec;
  if (fs::exists(path, ec)) {
    model = load_object_model(path);
    s.loaded = true;
  } else {
    TableModelLearningParams params;
    params.table = table;
    params.cancel = cancel;
    model = learn_table_model(robot, params).model;
    try {
      save_table_model(model, path);
      s.saved = true;
    } catch (const std::exception& e) {
      s.save_error = e.what();
    }
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (source) *source = s;
  return model;
}

TableModelCache::TableModelCache(std::shared_ptr<const hw::RobotDescription> robot,
                                 std::optional<std::string> file)
    : robot_(std::move(robot)), file_(std::move(file)) {
  if (!robot_) throw std::invalid_argument("TableModelCache: a robot description is required");
}

std::optional<std::string> TableModelCache::file_of(const TableDescription& table) const {
  if (!file_ || table == TableDescription{}) return file_;
  return (std::filesystem::path(*file_).parent_path() / "models" / (table_description_key(table) + ".bin"))
      .string();
}

TableModelCache::Entry& TableModelCache::entry(const TableDescription& table) {
  std::lock_guard lock(mutex_);
  std::unique_ptr<Entry>& e = entries_[table_description_key(table)];
  if (!e) e = std::make_unique<Entry>();
  return *e;
}

std::shared_ptr<const ObjectModel> TableModelCache::model(const TableDescription& table) {
  Entry& e = entry(table);
  std::lock_guard learning(e.learning);
  if (auto ready = model_if_ready(table)) return ready;
  TableModelSource source;
  std::shared_ptr<const ObjectModel> model;
  if (const std::optional<std::string> file = file_of(table)) {
    model = std::make_shared<const ObjectModel>(
        load_or_learn_table_model(*robot_, *file, &source, &cancel_, table));
  } else {
    const auto start = std::chrono::steady_clock::now();
    TableModelLearningParams params;
    params.table = table;
    params.cancel = &cancel_;
    model = std::make_shared<const ObjectModel>(learn_table_model(*robot_, params).model);
    source.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  std::lock_guard lock(mutex_);
  e.model = model;
  e.source = source;
  return model;
}

std::shared_ptr<const ObjectModel> TableModelCache::model_if_ready(const TableDescription& table) const {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(table_description_key(table));
  return it == entries_.end() ? nullptr : it->second->model;
}

TableModelSource TableModelCache::source(const TableDescription& table) const {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(table_description_key(table));
  return it == entries_.end() ? TableModelSource{} : it->second->source;
}

}  // namespace cocarry::sim
