#pragma once
// The carry task's phases and their transitions (seed section VI), as a pure function
// of the task state and what the robot observed this cycle. No I/O, no clocks of its
// own: the robot loop feeds it sim or wall time, so the same inputs give the same run.
//
// Nominal: wait_partner -> approach -> grasp -> wait_lift -> lift -> follow -> lower
//          -> release -> done
// Recovery: lowering too early: lower waits `settle_s` after setting down; a lift in
//             that time returns to follow (the human held the table too low, seed VII);
//           grip lost: regrasp (stop, open, realign, close) -> wait_lift; while
//             lowering, the table is being set down anyway: release;
//           tracking lost: relocalize (global registration; a held table is still
//             followed by touch) -> the phase it interrupted;
//           the partner gone from the far end of a held table: they let go and left,
//             which the robot cannot mend;
//           anything unrecoverable or a timeout: safe_stop (base stopped, table lowered,
//             grippers opened) -> failed, with a reason.

#include <cstdint>
#include <string>

namespace cocarry {

enum class CarryPhase : std::uint8_t {
  wait_partner,
  approach,
  grasp,
  wait_lift,
  lift,
  follow,
  lower,
  release,
  done,
  regrasp,
  relocalize,
  safe_stop,
  failed,
};

// Every phase, in the nominal order first (wait_partner .. done), then the recovery phases
// and the stops: what a client lists or draws.
inline constexpr CarryPhase kCarryPhases[] = {
    CarryPhase::wait_partner, CarryPhase::approach, CarryPhase::grasp,      CarryPhase::wait_lift,
    CarryPhase::lift,         CarryPhase::follow,   CarryPhase::lower,      CarryPhase::release,
    CarryPhase::done,         CarryPhase::regrasp,  CarryPhase::relocalize, CarryPhase::safe_stop,
    CarryPhase::failed};

enum class CarryPhaseKind : std::uint8_t {
  nominal,   // on the way of a carry that goes well
  recovery,  // mends a fault, then returns to a nominal phase
  stop,      // safe_stop and failed
};
const char* to_string(CarryPhaseKind kind);
CarryPhaseKind kind_of(CarryPhase phase);

const char* to_string(CarryPhase phase);
bool is_terminal(CarryPhase phase);
// The robot holds the table in this phase (its grippers are closed on it).
bool holds_table(CarryPhase phase);

// The sub-states of grasp and regrasp.
enum class GraspStage : std::uint8_t {
  realign,  // regrasp only: open, take the hands back to their driving pose, realign the base
  above,    // hands above the grasp points
  reach,    // hands down onto the grasp points
  close,    // grippers closing on the table's edge
};
inline constexpr GraspStage kGraspStages[] = {GraspStage::realign, GraspStage::above, GraspStage::reach,
                                              GraspStage::close};
const char* to_string(GraspStage stage);

// What the task knows this cycle, all derived from device data by perception and
// control (never from simulator ground truth).
struct CarryObservations {
  double t_s = 0;
  bool partner_ready = false;     // a confirmed person track stands at the far side of the table
  bool partner_present = false;   // a person track at the far end of the table (moving or not)
  bool table_tracked = false;     // the tracker has a valid table pose this cycle
  bool tracking_lost = false;     // the tracker's verdict: registration failed
  bool table_lifted = false;      // lift detector state: far end lifted by the human
  bool base_aligned = false;      // the base reached the approach pose relative to the table
  bool hands_at_grasp = false;    // the hands reached the grasp points
  bool grippers_closed = false;   // both grippers closed on the table's border
  bool grip_lost = false;         // a gripper slipped off or the hands lost the table
  bool lift_complete = false;     // the trunk reached its carry height
  bool lower_complete = false;    // the trunk reached its set-down height
  bool grippers_open = false;     // both grippers report open
  bool cancel_requested = false;  // user cancel: stop safely
  bool device_error = false;      // a device reported an error: stop safely
  bool base_moving = false;       // odometry: the base drives or turns (a carry making headway)
};

// Why a carry ended in failed (the task's own verdict, from device data).
enum class CarryFailure : std::uint8_t {
  none,
  canceled,         // the user canceled
  device_error,     // a device reported an error
  no_partner,       // nobody came to the far end of the table
  approach_failed,  // the approach pose was not reached
  grasp_failed,     // the grasp (or a regrasp) was not reached
  not_lifted,       // the human never lifted the table
  lift_failed,      // the trunk did not reach its carry height
  grip_lost,        // the grip slipped too often
  tracking_lost,    // the table was lost and not found again
  partner_lost,     // nobody at the far end of a held table: they let go
  release_failed,   // the grippers did not open
  stalled,          // the table held up, but no headway for stall_s
};
inline constexpr CarryFailure kCarryFailures[] = {
    CarryFailure::none,          CarryFailure::canceled,        CarryFailure::device_error,
    CarryFailure::no_partner,    CarryFailure::approach_failed, CarryFailure::grasp_failed,
    CarryFailure::not_lifted,    CarryFailure::lift_failed,     CarryFailure::grip_lost,
    CarryFailure::tracking_lost, CarryFailure::partner_lost,    CarryFailure::release_failed,
    CarryFailure::stalled};
const char* to_string(CarryFailure failure);

struct CarryParams {
  bool wait_for_partner = true;      // RoboCup demo: wait until the person appears
  double partner_timeout_s = 120.0;  // give up waiting for a partner
  double approach_timeout_s = 60.0;
  double grasp_timeout_s = 20.0;
  double wait_lift_timeout_s = 120.0;
  double lift_timeout_s = 10.0;
  // After the robot has set its end down, the table must stay lowered this long before
  // release: time for a human who only held it too low to lift it again.
  double settle_s = 5.0;
  double release_timeout_s = 10.0;
  double relocalize_timeout_s = 10.0;
  int max_regrasps = 3;
  // A held table with nobody at its far end for this long: the partner let go and left.
  double partner_lost_s = 2.0;
  // A carry that holds the table up without headway this long has stalled (both partners
  // holding, neither getting on): set down safely and say so, rather than wait for a time
  // limit. Longer than any pause a guide makes on the way (hesitations of up to 2 s, a
  // wait for a passer-by, their own re-anchoring after 4-8 s held back), well inside the
  // 30 s within which a stall must end (issue 15).
  double stall_s = 20.0;
};

struct CarryState {
  CarryPhase phase = CarryPhase::wait_partner;
  double phase_start_s = 0;
  GraspStage grasp_stage = GraspStage::above;     // in grasp and regrasp; set when they are entered
  CarryPhase interrupted = CarryPhase::approach;  // where relocalize returns to
  int regrasps = 0;
  double lowered_since_s = -1;  // when the robot's end was set down in `lower` (-1: not yet)
  double partner_seen_s = -1;   // last time the partner was at the far end of a held table
  double headway_s = -1;        // last time the base moved while following
  std::string failure;          // set when the task ends in failed (or is heading there)
  CarryFailure failure_cause = CarryFailure::none;
  bool canceled = false;
};

// Advances the state by one cycle. Returns true when the phase changed.
bool step_carry(CarryState& state, const CarryObservations& obs, const CarryParams& params);

// What the grasp's sub-state advances on (in grasp and regrasp).
struct GraspProgress {
  bool grippers_open = false;
  bool base_aligned = false;
  bool hands_at_target = false;  // the hands reached the current stage's target
  bool trunk_at_height = false;  // the trunk reached the grasp height
};

// realign -> above once open, aligned and the hands back; above -> reach -> close each once
// the hands and the trunk reached their targets. Returns true when the stage changed.
bool step_grasp(CarryState& state, const GraspProgress& progress);

// The state the task starts in at time t_s.
CarryState initial_carry_state(const CarryParams& params, double t_s);

}  // namespace cocarry
