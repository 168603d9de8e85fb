#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "server/carry/telemetry_json.hpp"
#include "sim/trial/run_trial.hpp"

namespace cocarry::server {
namespace {

TEST(TelemetryJson, CarriesRobotAndTruthFields) {
  CarryRobotSnapshot snap;
  snap.t_s = 12.5;
  snap.phase = CarryPhase::follow;
  snap.odometry.x_m = 1.0;
  snap.odometry.y_m = -2.0;
  snap.odometry.yaw_rad = 0.3;
  snap.base_command.vx_m_s = 0.2;
  snap.base_command.wz_rad_s = -0.1;
  snap.follower.displacement_m = {0.04, -0.01};
  snap.left_command.torque_limit_nm[3] = 1.25;
  snap.right_activation(2, 5) = 0.75;
  snap.track.matched_surfels = 321;
  snap.track.lost = false;
  snap.lift.pitch_rad = 0.07;
  snap.lift.level = LiftLevel::lifted;
  snap.lift.event = LiftEvent::lifted;
  snap.people.push_back({});
  snap.people.back().id = 4;
  snap.people.back().position_m = {2.0, 0.5};

  sim::WorldGroundTruth truth;
  truth.robot.T_world_base = Eigen::Translation3d(3, 4, 0) * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ());
  truth.robot.steering_rad = {0.1, 0.2, 0.3, 0.4};
  truth.robot.wheel_speed_rad_s[7] = 9.0;
  truth.table.T_world_table =
      Eigen::Translation3d(1, 1, 0.87) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY());
  truth.grips[2] = {Eigen::Vector3d(3, 0, 5), true};
  truth.grips[3] = {Eigen::Vector3d(0, 4, 5), true};
  truth.grips[0] = {Eigen::Vector3d(100, 0, 0), true};  // a robot hand: not the human's force
  truth.passers_by.resize(2);
  truth.passers_by[0].name = "walker";
  truth.passers_by[0].T_world_human = Eigen::Isometry3d(Eigen::Translation3d(-1.5, 2.0, 0));
  truth.passers_by[1].present = false;  // not in the world now: not shown
  sim::WorldScore score;
  score.waypoint_times_s = {8.5};

  const nlohmann::json j = telemetry_json({snap, truth, score, nullptr}, 17);
  EXPECT_EQ(j.at("topic"), "telemetry");
  EXPECT_EQ(j.at("task"), 17);
  EXPECT_DOUBLE_EQ(j.at("t").get<double>(), 12.5);
  EXPECT_EQ(j.at("phase"), "follow");
  EXPECT_DOUBLE_EQ(j["base"]["odometry"]["y"].get<double>(), -2.0);
  EXPECT_NEAR(j["base"]["true"]["yaw"].get<double>(), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(j["base"]["true"]["x"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j["base"]["command"]["wz"].get<double>(), -0.1);
  EXPECT_DOUBLE_EQ(j["wheels"]["steering_rad"][2].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(j["wheels"]["speed_rad_s"][7].get<double>(), 9.0);
  EXPECT_DOUBLE_EQ(j["hands"]["displacement_m"][0].get<double>(), 0.04);
  EXPECT_DOUBLE_EQ(j["arms"]["left"]["torque_limit_nm"][3].get<double>(), 1.25);
  EXPECT_DOUBLE_EQ(j["arms"]["right"]["activation"][2][5].get<double>(), 0.75);
  EXPECT_EQ(j["arms"]["right"]["activation"].size(), 7u);
  EXPECT_NEAR(j["table"]["true"]["pitch"].get<double>(), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(j["table"]["true"]["z"].get<double>(), 0.87);
  EXPECT_DOUBLE_EQ(j.at("pitch").get<double>(), 0.07);
  EXPECT_EQ(j["lift"]["rest"]["level"], "lifted");
  EXPECT_EQ(j["lift"]["rest"]["event"], "lifted");
  EXPECT_EQ(j["tracker"]["matched_surfels"], 321);
  EXPECT_EQ(j["tracker"]["lost"], false);
  EXPECT_DOUBLE_EQ(j["human"]["interaction_force_horizontal_n"].get<double>(), 5.0);
  EXPECT_EQ(j["people"]["tracks"][0]["id"], 4);
  ASSERT_EQ(j["people"]["passers_by"].size(), 1u);
  EXPECT_EQ(j["people"]["passers_by"][0]["name"], "walker");
  EXPECT_DOUBLE_EQ(j["people"]["passers_by"][0]["true"]["x"].get<double>(), -1.5);
  EXPECT_DOUBLE_EQ(j["score"]["waypoint_times_s"][0].get<double>(), 8.5);
}

TEST(TelemetryJson, CameraStampTrackerTimeAndCollisionPlaces) {
  CarryRobotSnapshot snap;
  sim::WorldGroundTruth truth;
  sim::WorldScore score;
  for (int i = 0; i < 25; ++i)
    score.collisions.push_back({0.5 * i, "robot", "wall " + std::to_string(i), i * 0.1, -1.0});
  const nlohmann::json before = telemetry_json({snap, truth, score, nullptr}, 1);
  EXPECT_TRUE(before["camera"]["stamp_s"].is_null());
  EXPECT_DOUBLE_EQ(before["tracker"]["cycle_ms"].get<double>(), 0.0);

  RgbdFrame frame;
  frame.stamp_s = 3.25;
  const nlohmann::json j = telemetry_json({snap, truth, score, &frame, 7.5}, 1);
  EXPECT_DOUBLE_EQ(j["camera"]["stamp_s"].get<double>(), 3.25);
  EXPECT_DOUBLE_EQ(j["tracker"]["cycle_ms"].get<double>(), 7.5);
  EXPECT_EQ(j["score"]["collisions"], 25);
  // The latest 20, oldest first, with where they happened.
  const nlohmann::json& events = j["score"]["collision_events"];
  ASSERT_EQ(events.size(), 20u);
  EXPECT_EQ(events[0]["other"], "wall 5");
  EXPECT_EQ(events[19]["other"], "wall 24");
  EXPECT_DOUBLE_EQ(events[19]["x"].get<double>(), 2.4);
  EXPECT_DOUBLE_EQ(events[19]["y"].get<double>(), -1.0);
  EXPECT_DOUBLE_EQ(events[19]["t_s"].get<double>(), 12.0);
  EXPECT_EQ(events[19]["body"], "robot");
}

TEST(TelemetryJson, IdleAndTaskEvents) {
  const nlohmann::json idle = idle_telemetry_json(2);
  EXPECT_TRUE(idle.at("idle").get<bool>());
  EXPECT_TRUE(idle.at("task").is_null());
  EXPECT_EQ(idle.at("queued"), 2);
  const nlohmann::json task = task_event_json(5, "running", "approach");
  EXPECT_EQ(task.dump(), R"({"id":5,"phase":"approach","state":"running","topic":"task"})");
}

}  // namespace
}  // namespace cocarry::server
