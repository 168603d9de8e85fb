// The default table model: learned the way the paper trains it (section V.B.2), from
// several RGB-D views of the table standing on the floor, segmented by a box in the
// table's reference frame and fused into one surfel map in that frame, with the SIFT
// features of the segmented views for global registration.
//
// The training views' camera poses come from the renderer here, which is what the
// checkerboard marker gives the real procedure; the views themselves carry the
// sensor's full error model.

#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <vector>

#include "core/perception/global_registration.hpp"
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

// SIFT features of a view on the table (inside the segmentation box), in the table frame.
void add_features(const RgbdFrame& frame, const Eigen::Isometry3d& T_table_camera,
                  const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max,
                  std::vector<ModelFeature>& out) {
  const CameraIntrinsics& K = frame.intrinsics;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(K.width) * K.height, 0);
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const float z = frame.depth_m[v * K.width + u];
      if (!(z > 0)) continue;
      const Eigen::Vector3d p =
          T_table_camera * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
      if ((p.array() >= box_min.array()).all() && (p.array() <= box_max.array()).all())
        mask[v * K.width + u] = 255;
    }
  const FrameFeatures f = extract_features(frame, 500, mask.data());
  for (std::size_t i = 0; i < f.points_m.size(); ++i) {
    ModelFeature feature;
    feature.position_m = (T_table_camera * f.points_m[i]).cast<float>();
    feature.descriptor.assign(
        f.descriptors.begin() + static_cast<std::ptrdiff_t>(i * f.descriptor_size),
        f.descriptors.begin() + static_cast<std::ptrdiff_t>((i + 1) * f.descriptor_size));
    out.push_back(std::move(feature));
  }
}

ObjectModel learn_table_model() {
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
  // Features also from the views at the robot's camera resolutions: SIFT's scale space
  // starts at the image's own resolution, so a 160x120 frame has no keypoints as fine as
  // a 640x480 view's.
  std::vector<std::unique_ptr<RgbdRenderer>> feature_renderers;
  for (int width : {320, 160}) {
    RgbdRendererParams r = render;
    r.kinect.width = width;
    r.kinect.height = width * 3 / 4;
    feature_renderers.push_back(std::make_unique<RgbdRenderer>(r));
  }

  ObjectModel model(SurfelTrackerParams{}.scene_map);
  const Eigen::Isometry3d T_world_table = truth.table.T_world_table;
  const TableGroundTruth& t = truth.table;
  SurfelInsertOptions segment;
  segment.crop = true;
  segment.T_box_map = Eigen::Isometry3d::Identity();  // the map frame is the table frame
  segment.box_min_m = Eigen::Vector3d(-0.5 * t.length_m - 0.03, -0.5 * t.width_m - 0.03, -t.height_m + 0.02);
  segment.box_max_m = Eigen::Vector3d(0.5 * t.length_m + 0.03, 0.5 * t.width_m + 0.03, 0.03);
  RgbdFrame frame, small;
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
      const Eigen::Isometry3d T_table_camera = T_world_table.inverse() * T_world_camera;
      renderer.render(scene.scene(), T_world_camera, 0.0, index, frame);
      model.map.add_frame(frame, T_table_camera, segment);
      add_features(frame, T_table_camera, segment.box_min_m, segment.box_max_m, model.features);
      for (const auto& r : feature_renderers) {
        r->render(scene.scene(), T_world_camera, 0.0, index, small);
        add_features(small, T_table_camera, segment.box_min_m, segment.box_max_m, model.features);
      }
      ++index;
    }
  }
  model.map.finalize();
  return model;
}

}  // namespace

const ObjectModel& default_table_object_model() {
  static std::once_flag once;
  static std::unique_ptr<ObjectModel> model;
  std::call_once(once, [] { model = std::make_unique<ObjectModel>(learn_table_model()); });
  return *model;
}

const SurfelMap& default_table_model() { return default_table_object_model().map; }

}  // namespace cocarry::sim
