#pragma once
// A Dynamixel bus emulator: servos of the models in hw/dynamixel/models.cpp, each with its
// control table as bytes, answering instruction packets the way the e-manual says a servo
// does (status return level, return delay time, error bits, broadcast rules), backed by a
// simple servo model. PtyBus (pty_bus.hpp) puts it on a pseudo-terminal at a baud rate.
// This is test and tool code: it allocates freely.

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "hw/dynamixel/control_table.hpp"
#include "hw/dynamixel/protocol.hpp"

namespace cocarry::hw::dxl::emu {

// The servo as a torque-limited proportional position controller on an overdamped joint
// (a geared DC motor is dominated by its back-EMF): velocity = no-load speed x net torque
// / stall torque, net torque = clamp(stiffness x error) at the torque limit + the external
// torque. A larger external torque than the limit back-drives the horn, as on the real
// servo. Units are the servo's own (horn radians, N m).
struct ServoModelParams {
  // Torque per radian of position error, as a fraction of the stall torque [1/rad]. The
  // RX/EX default compliance slope (32) reaches full torque after about 30 ticks (0.15
  // rad); a stiffer loop only shortens the approach.
  double stiffness_per_rad = 8.0;
  double step_s = 0.0005;  // integration step of advance()
};

// Faults to inject, per servo.
struct ServoFaults {
  bool silent = false;          // answers nothing (a cut cable, a dead servo)
  int drop_replies = 0;         // the next n status packets are not sent
  int corrupt_replies = 0;      // the next n status packets have one byte flipped
  std::uint8_t error_bits = 0;  // 1.0: error byte bits on every status packet;
                                // 2.0: Hardware Error Status bits (and the alert bit)
};

class EmulatedServo {
 public:
  EmulatedServo(const ModelSpec& model, std::uint8_t id, ServoModelParams params = {});

  const ModelSpec& model() const { return model_; }
  std::uint8_t id() const { return id_; }
  ServoFaults& faults() { return faults_; }
  const ServoFaults& faults() const { return faults_; }

  // Moves the servo model on by dt [s].
  void advance(double dt_s);
  // A READ of the control table: fills out, returns the status error byte (0, or the
  // 1.0 range bit / 2.0 access error for addresses beyond the table).
  std::uint8_t read(std::uint16_t address, std::span<std::uint8_t> out);
  // A WRITE: returns the error byte (read-only register, angle limit, 2.0 EEPROM while
  // the torque is on); a refused write changes nothing.
  std::uint8_t write(std::uint16_t address, std::span<const std::uint8_t> data);
  // The error byte every status packet carries (the injected hardware faults).
  std::uint8_t status_error() const;

  std::uint32_t reg(Reg reg) const;
  void set_reg(Reg reg, std::uint32_t value);
  double horn_angle_rad() const { return angle_rad_; }  // from the centre tick
  double horn_velocity_rad_s() const { return velocity_rad_s_; }
  void set_horn_angle(double rad) { angle_rad_ = rad; }
  void set_external_torque(double nm) { external_torque_nm_ = nm; }
  double motor_torque_nm() const { return motor_torque_nm_; }
  std::uint32_t return_delay_us() const;
  // External: something else (DeviceBackedArm) is the servo's mechanics; it sets the
  // present registers, and advance() leaves them alone.
  void set_external(bool external) { external_ = external; }
  bool external() const { return external_; }

 private:
  void refresh_present();  // present position, speed, load registers from the model
  std::uint32_t get(const RegisterSpec& r) const;
  void put(const RegisterSpec& r, std::uint32_t value);

  const ModelSpec& model_;
  std::uint8_t id_;
  ServoModelParams params_;
  ServoFaults faults_;
  std::vector<std::uint8_t> table_;
  double angle_rad_ = 0, velocity_rad_s_ = 0, external_torque_nm_ = 0, motor_torque_nm_ = 0;
  bool external_ = false;
};

// Told of each instruction packet the bus takes, before its answers are made and after
// its writes are applied.
class InstructionObserver {
 public:
  virtual ~InstructionObserver() = default;
  virtual void before(const DecodedPacket& /*instruction*/) {}
  virtual void after(const DecodedPacket& /*instruction*/) {}
};

// One status packet the bus emulator sends, after `delay_s` of silence on the line.
struct Reply {
  std::vector<std::uint8_t> bytes;
  double delay_s = 0;
  std::uint8_t id = 0;
};

struct BusEmulatorStats {
  std::uint64_t instructions = 0;  // valid instruction packets taken
  std::uint64_t replies = 0;       // status packets sent
  std::uint64_t dropped = 0;       // status packets a fault swallowed
  std::uint64_t corrupted = 0;
  std::uint64_t bad_packets = 0;  // checksum / length errors in what was received
};

class BusEmulator {
 public:
  explicit BusEmulator(Protocol protocol, ServoModelParams model_params = {});

  Protocol protocol() const { return protocol_; }
  // Adds a servo; throws std::invalid_argument for a duplicate id, an id out of range or
  // a model of the other protocol.
  EmulatedServo& add(const ModelSpec& model, std::uint8_t id);
  EmulatedServo* servo(std::uint8_t id);
  // Moves every servo model on by dt [s].
  void advance(double dt_s);
  // Takes bytes from the line; appends the status packets they call for to replies, in
  // the order the servos send them.
  void receive(std::span<const std::uint8_t> bytes, std::vector<Reply>& replies);
  const BusEmulatorStats& stats() const { return stats_; }
  // The observer must outlive the bus or be removed.
  void add_observer(InstructionObserver* observer) { observers_.push_back(observer); }

 private:
  void handle(const DecodedPacket& packet, std::vector<Reply>& replies);
  void answer(EmulatedServo& servo, std::uint8_t error, std::span<const std::uint8_t> params,
              std::vector<Reply>& replies);
  void answer_ping(EmulatedServo& servo, std::vector<Reply>& replies);
  bool answers(const EmulatedServo& servo, std::uint8_t instruction, bool broadcast) const;
  void sync_write(std::span<const std::uint8_t> p);
  void read_each(std::span<const std::uint8_t> p, bool bulk, std::vector<Reply>& replies);

  Protocol protocol_;
  ServoModelParams model_params_;
  std::map<std::uint8_t, std::unique_ptr<EmulatedServo>> servos_;
  PacketDecoder decoder_;
  DecodedPacket packet_;
  BusEmulatorStats stats_;
  std::vector<InstructionObserver*> observers_;
};

}  // namespace cocarry::hw::dxl::emu
