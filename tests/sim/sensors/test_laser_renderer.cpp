#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/mesh.hpp"
#include "sim/sensors/scene.hpp"

namespace cocarry::sim {
namespace {

TEST(LaserRenderer, S300FanHas541Beams) {
  LaserRenderer l(sick_s300_params());
  EXPECT_EQ(l.beam_count(), 541);
  EXPECT_THROW(LaserRenderer([] {
                 LaserParams p;
                 p.angle_increment_rad = 0;
                 return p;
               }()),
               std::invalid_argument);
}

TEST(LaserRenderer, RangesToAWallAtKnownDistance) {
  const double d = 3.0;
  Scene scene;
  scene.add_static(
      make_wall({static_cast<float>(d), -20}, {static_cast<float>(d), 20}, 0.1f, 2.0f, {100, 100, 100}));
  scene.commit();
  LaserParams p = sick_s300_params();
  p.noise = false;
  LaserRenderer l(p);
  LaserScan scan;
  const Eigen::Isometry3d T_world_laser(Eigen::Translation3d(0, 0, 0.24));
  l.render(scene, T_world_laser, 2.0, 0, scan);
  ASSERT_EQ(scan.ranges_m.size(), 541u);
  EXPECT_EQ(scan.stamp_s, 2.0);
  const double face = d - 0.05;  // wall centred on x = d, 0.1 m thick
  int checked = 0;
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double a = scan.angle_min_rad + scan.angle_increment_rad * static_cast<double>(i);
    if (std::cos(a) > 0.2) {
      EXPECT_NEAR(scan.ranges_m[i], face / std::cos(a), 1e-3) << "beam " << i;
      ++checked;
    } else if (std::cos(a) <= 0) {
      EXPECT_TRUE(std::isinf(scan.ranges_m[i])) << "beam " << i << " looks away from the wall";
    }
  }
  EXPECT_GT(checked, 300);
  // The beam straight ahead is index 270.
  EXPECT_NEAR(scan.ranges_m[270], face, 1e-3);
}

TEST(LaserRenderer, RangeNoiseHasTheConfiguredSpreadAndIsSeeded) {
  Scene scene;
  scene.add_static(make_wall({2, -20}, {2, 20}, 0.1f, 2.0f, {100, 100, 100}));
  scene.commit();
  LaserParams p = sick_s300_params();
  p.range_sigma_m = 0.02;
  LaserRenderer l(p);
  LaserScan a, b, c;
  const Eigen::Isometry3d T(Eigen::Translation3d(0, 0, 0.24));
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int s = 0; s < 20; ++s) {
    l.render(scene, T, 0, static_cast<std::uint64_t>(s), a);
    const double truth = 1.95;
    sum += a.ranges_m[270] - truth;
    sum2 += (a.ranges_m[270] - truth) * (a.ranges_m[270] - truth);
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(sd, 0.02, 0.01);
  l.render(scene, T, 0, 5, b);
  l.render(scene, T, 0, 5, c);
  EXPECT_EQ(b.ranges_m, c.ranges_m);
}

TEST(LaserRenderer, SeesALegInFrontOfTheWall) {
  Scene scene;
  scene.add_static(make_wall({4, -20}, {4, 20}, 0.1f, 2.0f, {100, 100, 100}));
  const BodyId leg = scene.add_body(make_limb(0.06f, 0.9f, {50, 50, 150}),
                                    Eigen::Isometry3d(Eigen::Translation3d(1.5, 0, 0)));
  scene.commit();
  LaserParams p = sick_s300_params();
  p.noise = false;
  LaserRenderer l(p);
  LaserScan s;
  l.render(scene, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.24)), 0, 0, s);
  EXPECT_NEAR(s.ranges_m[270], 1.44, 0.01);
  // Raise the leg above the scan plane: the beam reaches the wall.
  scene.set_body_pose(leg, Eigen::Isometry3d(Eigen::Translation3d(1.5, 0, 0.5)));
  scene.commit();
  l.render(scene, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.24)), 0, 0, s);
  EXPECT_NEAR(s.ranges_m[270], 3.95, 0.01);
}

}  // namespace
}  // namespace cocarry::sim
