// The sensors on the real simulated world (sim/world): a carry start pose of a shipped
// parcours rendered through WorldScene.
#include <gtest/gtest.h>

#include <cmath>

#include "hw/robot/urdf_loader.hpp"
#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/world_scene.hpp"
#include "sim/world/world.hpp"

namespace cocarry::sim {
namespace {

struct Trial {
  World world;
  explicit Trial(const char* parcours)
      : world(load_builtin_parcours(parcours), hw::load_default_robot(), params()) {}
  static WorldParams params() {
    WorldParams p;
    p.start_grasped = true;
    return p;
  }
};

TEST(WorldIntegration, CameraSeesTheTableAndLasersSeeTheWorld) {
  Trial trial("parcours1");
  WorldGroundTruth gt;
  trial.world.fill_ground_truth(gt);
  WorldScene scene(gt);
  EXPECT_EQ(scene.table_body_count(), static_cast<int>(gt.table.parts.size()));
  EXPECT_EQ(scene.human_body_count(), static_cast<int>(gt.human.parts.size()));

  RgbdRendererParams p;
  p.kinect.noise = false;
  RgbdRenderer camera(p);
  RgbdFrame frame;
  camera.render(scene.scene(), gt.robot.T_world_camera, gt.stamp_s, 0, frame);
  int valid = 0;
  for (float z : frame.depth_m) valid += z > 0;
  EXPECT_GT(valid, 160 * 120 / 3) << "most of the view should have depth";

  // The table centre, if in view, is seen at its depth unless an arm covers it.
  const Eigen::Vector3d c = gt.robot.T_world_camera.inverse() * gt.table.T_world_table.translation();
  const auto& in = camera.intrinsics();
  if (c.z() > 0.5) {
    const int u = static_cast<int>(std::lround(in.fx * c.x() / c.z() + in.cx));
    const int v = static_cast<int>(std::lround(in.fy * c.y() / c.z() + in.cy));
    if (u >= 0 && v >= 0 && u < in.width && v < in.height) {
      const float z = frame.depth_m[static_cast<std::size_t>(v * in.width + u)];
      EXPECT_LE(z, c.z() + 0.02) << "nothing behind the table top is seen through it";
      EXPECT_GT(z, 0.3);
    }
  }

  LaserParams lp = sick_s300_params();
  lp.noise = false;
  LaserRenderer base_laser(lp);
  LaserScan scan;
  base_laser.render(scene.scene(), gt.robot.T_world_base_laser, gt.stamp_s, 0, scan);
  int returns = 0;
  double nearest = 1e9;
  for (float r : scan.ranges_m)
    if (std::isfinite(r)) {
      ++returns;
      nearest = std::min(nearest, double(r));
    }
  EXPECT_GT(returns, 100);
  EXPECT_GT(nearest, 0.1) << "the base laser must not see the base it sits in";

  // A second of simulation: the scene follows the world.
  trial.world.step_for(1.0);
  trial.world.fill_ground_truth(gt);
  scene.update(gt);
  RgbdFrame later;
  camera.render(scene.scene(), gt.robot.T_world_camera, gt.stamp_s, 1, later);
  EXPECT_EQ(later.depth_m.size(), frame.depth_m.size());
}

}  // namespace
}  // namespace cocarry::sim
