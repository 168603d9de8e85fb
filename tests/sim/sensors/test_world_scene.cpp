#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/sensors/demo_world.hpp"
#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/sim_devices.hpp"
#include "sim/sensors/world_scene.hpp"

namespace cocarry::sim {
namespace {

// Projects a world point into the camera; false if behind it or off-image.
bool project(const WorldGroundTruth& gt, const CameraIntrinsics& in, const Eigen::Vector3d& p_world, int& u,
             int& v, double& z) {
  const Eigen::Vector3d p = gt.robot.T_world_camera.inverse() * p_world;
  if (p.z() <= 0) return false;
  u = static_cast<int>(std::lround(in.fx * p.x() / p.z() + in.cx));
  v = static_cast<int>(std::lround(in.fy * p.y() / p.z() + in.cy));
  z = p.z();
  return u >= 0 && v >= 0 && u < in.width && v < in.height;
}

TEST(WorldScene, CameraSeesTheTableTopAtItsTruePose) {
  const WorldGroundTruth gt = make_demo_carry_world(0.5);
  WorldScene world(gt);
  RgbdRendererParams p;
  p.kinect.noise = false;
  RgbdRenderer r(p);
  RgbdFrame f;
  r.render(world.scene(), gt.robot.T_world_camera, 0, 0, f);
  // A point on the table top between the robot's hands.
  const Eigen::Vector3d on_top = gt.table.T_world_table * Eigen::Vector3d(-0.2, 0.0, 0.0);
  int u, v;
  double z;
  ASSERT_TRUE(project(gt, r.intrinsics(), on_top, u, v, z));
  const float d = f.depth_m[static_cast<std::size_t>(v * 160 + u)];
  EXPECT_NEAR(d, z, 0.01 + kinect_depth_step_m(z, p.kinect));
}

// The projector rays are cast only where the depth row admits a shadow; on the demo
// carry (table, arms, walking legs; both resolutions) the frames are those of a ray
// for every pixel. (A carry in the world: Trial.ProjectorRayCullingKeepsTheFramesOfACarry.)
TEST(WorldScene, ProjectorRayCullingKeepsTheFrames) {
  WorldScene world(make_demo_carry_world(0.0));
  for (const int width : {160, 640}) {
    RgbdRendererParams p;
    p.kinect.width = width;
    p.kinect.height = width * 3 / 4;
    RgbdRenderer culled(p);
    p.cull_projector_rays = false;
    RgbdRenderer cast_all(p);
    p.kinect.shadows = false;
    RgbdRenderer unshadowed(p);
    RgbdFrame a, b, c;
    std::size_t rays_culled = 0, rays_all = 0;
    int shadowed = 0;
    for (int k = 0; k < 8; ++k) {
      const WorldGroundTruth gt = make_demo_carry_world(0.5 * k);
      world.update(gt);
      culled.render(world.scene(), gt.robot.T_world_camera, 0, std::uint64_t(k), a);
      cast_all.render(world.scene(), gt.robot.T_world_camera, 0, std::uint64_t(k), b);
      unshadowed.render(world.scene(), gt.robot.T_world_camera, 0, std::uint64_t(k), c);
      for (std::size_t i = 0; i < a.depth_m.size(); ++i) {
        ASSERT_EQ(a.depth_m[i], b.depth_m[i]) << width << " px, frame " << k << ", pixel " << i;
        shadowed += c.depth_m[i] > 0 && b.depth_m[i] == 0;
      }
      rays_culled += culled.last_projector_rays();
      rays_all += cast_all.last_projector_rays();
    }
    EXPECT_GT(shadowed, 8 * width / 4) << "the frames have projector shadows";
    EXPECT_LT(rays_culled, rays_all / 4) << width;
  }
}

TEST(WorldScene, MovingTheWorldMovesTheBodies) {
  WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene world(gt);
  RgbdRendererParams p;
  p.kinect.noise = false;
  RgbdRenderer r(p);
  RgbdFrame before, after;
  r.render(world.scene(), gt.robot.T_world_camera, 0, 0, before);
  // The person walks but the robot and table stay: only the person's pixels change.
  WorldGroundTruth moved = gt;
  const WorldGroundTruth later = make_demo_carry_world(0.4);
  moved.human = later.human;
  moved.human.parts.resize(gt.human.parts.size());
  for (std::size_t i = 0; i < moved.human.parts.size(); ++i)
    moved.human.parts[i].T_world_part =
        Eigen::Translation3d(0, 0.6, 0) * gt.human.parts[i].T_world_part;  // sidestep 0.6 m
  world.update(moved);
  r.render(world.scene(), gt.robot.T_world_camera, 0, 0, after);
  int changed = 0;
  for (std::size_t i = 0; i < before.depth_m.size(); ++i) changed += before.depth_m[i] != after.depth_m[i];
  EXPECT_GT(changed, 100);
  WorldGroundTruth wrong = gt;
  wrong.human.parts.pop_back();
  EXPECT_THROW(world.update(wrong), std::invalid_argument);
}

TEST(WorldScene, BaseLaserSeesLegsAndTableLegsButNotTheBaseItSitsIn) {
  const WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene world(gt);
  LaserParams lp = sick_s300_params();
  lp.noise = false;
  LaserRenderer laser(lp);
  LaserScan scan;
  laser.render(world.scene(), gt.robot.T_world_base_laser, 0, 0, scan);
  const Eigen::Isometry3d T_laser_world = gt.robot.T_world_base_laser.inverse();
  auto expect_hit_near = [&](const Eigen::Vector3d& p_world, double radius, const char* what) {
    const Eigen::Vector3d p = T_laser_world * p_world;
    const double a = std::atan2(p.y(), p.x());
    const auto i = static_cast<std::size_t>(std::lround((a - scan.angle_min_rad) / scan.angle_increment_rad));
    ASSERT_LT(i, scan.ranges_m.size());
    EXPECT_NEAR(scan.ranges_m[i], p.head<2>().norm() - radius, 0.03) << what;
  };
  // Near table legs (the robot's end) lie in the fan, unoccluded.
  expect_hit_near(gt.table.leg_feet_world_m[0], gt.table.leg_radius_m, "table leg -x-y");
  expect_hit_near(gt.table.leg_feet_world_m[1], gt.table.leg_radius_m, "table leg -x+y");
  // No beam returns from inside the base: sideways and backwards the base's own walls
  // would be 0.23-0.35 m away; the nearest real thing there is much farther.
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double a = scan.angle_min_rad + scan.angle_increment_rad * static_cast<double>(i);
    if (std::abs(a) >= std::numbers::pi / 3) {
      EXPECT_GT(scan.ranges_m[i], 0.5f) << "beam " << i;
    }
  }
  // The chest laser sees the person's trunk straight ahead.
  LaserParams cp = chest_laser_params();
  cp.noise = false;
  LaserRenderer chest(cp);
  chest.render(world.scene(), gt.robot.T_world_chest_laser, 0, 0, scan);
  const Eigen::Vector3d trunk = gt.human.T_world_human.translation();
  const double expected = trunk.x() - gt.robot.T_world_chest_laser.translation().x() - 0.11;
  const auto ahead = static_cast<std::size_t>(std::lround(-scan.angle_min_rad / scan.angle_increment_rad));
  EXPECT_NEAR(scan.ranges_m[ahead], expected, 0.02);
}

TEST(SimDevices, CameraDeliversAt30HzOfSimTimeAndNoDataBetween) {
  const WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene world(gt);
  double now = 0.0;
  SimRgbdCamera camera(
      world.scene(), RgbdRendererParams{}, [&] { return now; }, [&] { return gt.robot.T_world_camera; },
      30.0);
  RgbdFrame frame;
  int ok = 0;
  for (int step = 0; step < 1000; ++step) {  // 1 s at 1 kHz
    now = step * 0.001;
    const DeviceStatus s = camera.read(frame);
    if (s == DeviceStatus::ok) {
      ++ok;
      EXPECT_EQ(frame.stamp_s, now);
    } else {
      EXPECT_EQ(s, DeviceStatus::no_data);
    }
  }
  EXPECT_EQ(ok, 30);
  EXPECT_EQ(camera.frames_rendered(), 30u);
  EXPECT_TRUE(camera.last_T_world_camera().isApprox(gt.robot.T_world_camera));
  EXPECT_EQ(frame.depth_m.size(), 160u * 120u);

  SimLaserScanner laser(
      world.scene(), sick_s300_params(), [&] { return now; }, [&] { return gt.robot.T_world_base_laser; });
  LaserScan scan;
  ok = 0;
  for (int step = 0; step < 1000; ++step) {
    now = 1.0 + step * 0.001;
    ok += laser.read(scan) == DeviceStatus::ok;
  }
  EXPECT_EQ(ok, 25);
  EXPECT_EQ(scan.ranges_m.size(), 541u);
}

TEST(SimDevices, LatentCameraDeliversEachFrameOnePeriodLateWithItsExposureAndPixels) {
  WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene latent_world(gt), direct_world(gt);
  double now = 0.0;
  int captures = 0;
  const Eigen::Isometry3d T_world_camera0 = gt.robot.T_world_camera;
  // The scene changes at every capture (the camera turns), so a frame rendered from the
  // scene as it is at delivery would differ from the one exposed.
  auto pose_at = [&](double t) {
    return T_world_camera0 * Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitY());
  };
  SimRgbdCamera latent(
      latent_world.scene(), RgbdRendererParams{}, [&] { return now; }, [&] { return pose_at(now); }, 20.0,
      0.05,
      [&] {
        ++captures;
        gt.table.parts[0].T_world_part.translation().z() += 0.01;
        latent_world.update(gt);
      });
  SimRgbdCamera direct(
      direct_world.scene(), RgbdRendererParams{}, [&] { return now; }, [&] { return pose_at(now); }, 20.0);
  std::vector<RgbdFrame> exposed;
  RgbdFrame latent_frame, direct_frame;
  int delivered = 0;
  for (int step = 0; step <= 1000; ++step) {  // 1 s at 1 kHz
    now = step * 0.001;
    const bool latent_ok = latent.read(latent_frame) == DeviceStatus::ok;
    direct_world.update(gt);  // as the latent camera's hook left it at its last capture
    if (direct.read(direct_frame) == DeviceStatus::ok) exposed.push_back(direct_frame);
    if (latent_ok) {
      ASSERT_LT(static_cast<std::size_t>(delivered), exposed.size());
      const RgbdFrame& expected = exposed[static_cast<std::size_t>(delivered)];
      EXPECT_NEAR(latent_frame.stamp_s, now - 0.05, 1e-9);
      EXPECT_EQ(latent_frame.stamp_s, expected.stamp_s);
      EXPECT_EQ(latent_frame.depth_m, expected.depth_m) << "frame " << delivered;
      EXPECT_EQ(latent_frame.rgb, expected.rgb) << "frame " << delivered;
      EXPECT_TRUE(latent.last_T_world_camera().isApprox(pose_at(latent_frame.stamp_s)));
      ++delivered;
    }
  }
  EXPECT_EQ(captures, 21);   // exposures at 0, 0.05, ..., 1.0
  EXPECT_EQ(delivered, 20);  // the last one is still in flight
  EXPECT_EQ(latent.frames_rendered(), 20u);
}

TEST(SimDevices, LatentCameraDeliversEarlyRatherThanHoldTwoFrames) {
  const WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene world(gt);
  double now = 0.0;
  // 30 Hz read every 10 ms: exposures at 0, 40, 70, 100 ms; with a full period of latency
  // the frame of 40 ms would be due at 73.3 ms, after the next exposure at 70 ms.
  SimRgbdCamera camera(
      world.scene(), RgbdRendererParams{}, [&] { return now; }, [&] { return gt.robot.T_world_camera; }, 30.0,
      1.0 / 30.0);
  RgbdFrame frame;
  std::vector<std::pair<double, double>> stamp_and_delivery;
  for (int step = 0; step <= 10; ++step) {
    now = step * 0.01;
    if (camera.read(frame) == DeviceStatus::ok) stamp_and_delivery.emplace_back(frame.stamp_s, now);
  }
  ASSERT_EQ(stamp_and_delivery.size(), 3u);
  EXPECT_DOUBLE_EQ(stamp_and_delivery[0].first, 0.0);
  EXPECT_DOUBLE_EQ(stamp_and_delivery[0].second, 0.04);
  EXPECT_DOUBLE_EQ(stamp_and_delivery[1].first, 0.04);
  EXPECT_DOUBLE_EQ(stamp_and_delivery[1].second, 0.07);  // early: the next one is exposed
  EXPECT_DOUBLE_EQ(stamp_and_delivery[2].first, 0.07);
  EXPECT_DOUBLE_EQ(stamp_and_delivery[2].second, 0.1);
}

TEST(SimDevices, CameraRejectsALatencyBeyondOnePeriod) {
  const WorldGroundTruth gt = make_demo_carry_world(0.0);
  WorldScene world(gt);
  auto make = [&](double latency_s) {
    SimRgbdCamera camera(
        world.scene(), RgbdRendererParams{}, [] { return 0.0; }, [&] { return gt.robot.T_world_camera; },
        20.0, latency_s);
  };
  EXPECT_NO_THROW(make(0.05));
  EXPECT_THROW(make(0.051), std::invalid_argument);
  EXPECT_THROW(make(-0.01), std::invalid_argument);
}

TEST(SampleClock, RejectsNonPositiveRate) { EXPECT_THROW(SampleClock(0.0), std::invalid_argument); }

}  // namespace
}  // namespace cocarry::sim
