// The default table model: learned the way the paper trains it (section V.B.2), from
// several RGB-D views of the table standing on the floor, segmented by a box in the
// table's reference frame and fused into one surfel map in that frame.
//
// The training views' camera poses come from the renderer here, which is what the
// checkerboard marker gives the real procedure; the views themselves carry the
// sensor's full error model.

#include <cmath>
#include <mutex>
#include <numbers>

#include "hw/robot/urdf_loader.hpp"
#include "sim/sensors/demo_world.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/world_scene.hpp"
#include "sim/trial/run_trial.hpp"
#include "sim/world/world.hpp"

namespace cocarry::sim {
namespace {

Parcours training_room() {
  Parcours p;
  p.name = "training";
  p.route_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)};
  p.goal.table = {1, 0, 0};
  p.table_start = {0, 0, 0};
  p.robot_start = {-3, 0, 0};
  p.human_start = {3, 0, 0};
  return p;
}

SurfelMap learn_table_model() {
  const Parcours room = training_room();
  const hw::RobotDescription robot = hw::load_default_robot();
  World world(room, robot, WorldParams{});
  WorldGroundTruth truth = world.ground_truth();
  // Only the table and the floor: the robot and the human are elsewhere in training.
  truth.robot.links.clear();
  truth.human.parts.clear();
  WorldScene scene(truth);

  RgbdRendererParams render;
  render.kinect.width = 640;
  render.kinect.height = 480;
  render.threads = 1;
  render.seed = 7;
  RgbdRenderer renderer(render);

  SurfelMap model(SurfelTrackerParams{}.scene_map);
  const Eigen::Isometry3d T_world_table = truth.table.T_world_table;
  const TableGroundTruth& t = truth.table;
  SurfelInsertOptions segment;
  segment.crop = true;
  segment.T_box_map = Eigen::Isometry3d::Identity();  // the map frame is the table frame
  segment.box_min_m = Eigen::Vector3d(-0.5 * t.length_m - 0.03, -0.5 * t.width_m - 0.03, -t.height_m + 0.02);
  segment.box_max_m = Eigen::Vector3d(0.5 * t.length_m + 0.03, 0.5 * t.width_m + 0.03, 0.03);
  RgbdFrame frame;
  int index = 0;
  // Views around the table at the heights and distances the robot's head sees it from.
  for (double height_m : {1.2, 1.6}) {
    for (int k = 0; k < 8; ++k) {
      const double angle = std::numbers::pi * (0.5 + k / 4.0);
      const double distance_m = 1.6 + 0.3 * (k % 2);
      const Eigen::Vector3d eye =
          T_world_table *
          Eigen::Vector3d(distance_m * std::cos(angle), distance_m * std::sin(angle), height_m - t.height_m);
      const Eigen::Isometry3d T_world_camera = look_at(eye, T_world_table * Eigen::Vector3d(0, 0, -0.2));
      renderer.render(scene.scene(), T_world_camera, 0.0, index++, frame);
      model.add_frame(frame, T_world_table.inverse() * T_world_camera, segment);
    }
  }
  model.finalize();
  return model;
}

}  // namespace

const SurfelMap& default_table_model() {
  static std::once_flag once;
  static std::unique_ptr<SurfelMap> model;
  std::call_once(once, [] { model = std::make_unique<SurfelMap>(learn_table_model()); });
  return *model;
}

}  // namespace cocarry::sim
