#pragma once
// Device interfaces: everything the robot loop may read from or write to a robot.
// They are the information boundary: core sees the world only through these types,
// exactly what a real robot's devices give (RGB-D frames, laser scans, joint encoders,
// odometry). Simulated devices (sim/) and drivers (hw/) implement them.
//
// Convention (ros2_control style): read() fills a caller-owned struct and returns a
// status; write() takes a command. Neither allocates once the caller's buffers have
// their size, so both may be called from the control loop.

#include <array>
#include <cstdint>
#include <vector>

namespace cocarry {

enum class DeviceStatus : std::uint8_t {
  ok,       // fresh data read / command accepted
  no_data,  // nothing new since the last read (e.g. camera between frames)
  error,    // device fault; the caller should stop safely
};

inline constexpr int kArmDof = 7;

// Pinhole intrinsics of a registered RGB-D image, in pixels.
struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// A registered RGB-D frame in the camera's optical frame (x right, y down, z forward).
struct RgbdFrame {
  double stamp_s = 0;  // device time of exposure
  CameraIntrinsics intrinsics;
  std::vector<std::uint8_t> rgb;  // width*height*3, row-major, R,G,B
  std::vector<float> depth_m;     // width*height, metres along z; 0 = no measurement
};

// A planar laser scan in the scanner's frame (x forward, counter-clockwise angles).
struct LaserScan {
  double stamp_s = 0;
  double angle_min_rad = 0;
  double angle_increment_rad = 0;
  double range_min_m = 0;
  double range_max_m = 0;
  std::vector<float> ranges_m;  // +infinity = no return within range_max_m
};

using ArmVector = std::array<double, kArmDof>;

// Encoders of one arm's servos (shoulder to wrist).
struct ArmJointState {
  double stamp_s = 0;
  ArmVector position_rad{};
  ArmVector velocity_rad_s{};
  ArmVector effort_nm{};  // present load as the servo reports it
};

// Position goal and torque limit per servo (Dynamixel style: the servo acts as a
// stiff spring that saturates at the limit, so a larger external torque back-drives it).
struct ArmServoCommand {
  ArmVector goal_rad{};
  ArmVector torque_limit_nm{};
};

class ArmServos {
 public:
  virtual ~ArmServos() = default;
  virtual DeviceStatus read(ArmJointState& state) = 0;
  virtual DeviceStatus write(const ArmServoCommand& command) = 0;
};

struct GripperState {
  double opening = 1.0;  // 1 = fully open, 0 = fully closed (finger encoder)
  double effort = 0.0;   // normalised present load 0..1; high while squeezing an object
};

class Gripper {
 public:
  virtual ~Gripper() = default;
  virtual DeviceStatus read(GripperState& state) = 0;
  virtual DeviceStatus write(bool close) = 0;
};

// A single positioned joint with its own servo: trunk lift (m), torso yaw (rad),
// head pan or tilt (rad).
struct ScalarJointState {
  double position = 0;
  double velocity = 0;
};

class PositionJoint {
 public:
  virtual ~PositionJoint() = default;
  virtual DeviceStatus read(ScalarJointState& state) = 0;
  virtual DeviceStatus write(double goal_position) = 0;
};

// Body twist of the omnidirectional base in the base frame (x forward, y left).
struct BaseTwist {
  double vx_m_s = 0;
  double vy_m_s = 0;
  double wz_rad_s = 0;
};

// Wheel odometry: integrated base pose in the odometry frame (drifts over time).
struct Odometry {
  double stamp_s = 0;
  double x_m = 0, y_m = 0, yaw_rad = 0;
  BaseTwist twist;  // measured body twist
};

class Base {
 public:
  virtual ~Base() = default;
  virtual DeviceStatus read(Odometry& odometry) = 0;
  virtual DeviceStatus write(const BaseTwist& command) = 0;
};

class RgbdCamera {
 public:
  virtual ~RgbdCamera() = default;
  virtual DeviceStatus read(RgbdFrame& frame) = 0;
};

class LaserScanner {
 public:
  virtual ~LaserScanner() = default;
  virtual DeviceStatus read(LaserScan& scan) = 0;
};

// Everything one robot exposes; pointers are non-owning and never null for a
// complete robot.
struct RobotDevices {
  ArmServos* left_arm = nullptr;
  ArmServos* right_arm = nullptr;
  Gripper* left_gripper = nullptr;
  Gripper* right_gripper = nullptr;
  PositionJoint* trunk_lift = nullptr;  // metres
  PositionJoint* torso_yaw = nullptr;   // radians
  PositionJoint* head_pan = nullptr;    // radians
  PositionJoint* head_tilt = nullptr;   // radians
  Base* base = nullptr;
  RgbdCamera* camera = nullptr;
  LaserScanner* base_laser = nullptr;
  LaserScanner* chest_laser = nullptr;
};

}  // namespace cocarry
