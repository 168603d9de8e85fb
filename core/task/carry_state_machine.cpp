#include "core/task/carry_state_machine.hpp"

namespace cocarry {

const char* to_string(CarryPhase phase) {
  switch (phase) {
    case CarryPhase::wait_partner:
      return "wait_partner";
    case CarryPhase::approach:
      return "approach";
    case CarryPhase::grasp:
      return "grasp";
    case CarryPhase::wait_lift:
      return "wait_lift";
    case CarryPhase::lift:
      return "lift";
    case CarryPhase::follow:
      return "follow";
    case CarryPhase::lower:
      return "lower";
    case CarryPhase::release:
      return "release";
    case CarryPhase::done:
      return "done";
    case CarryPhase::regrasp:
      return "regrasp";
    case CarryPhase::relocalize:
      return "relocalize";
    case CarryPhase::safe_stop:
      return "safe_stop";
    case CarryPhase::failed:
      return "failed";
  }
  return "unknown";
}

CarryPhaseKind kind_of(CarryPhase phase) {
  switch (phase) {
    case CarryPhase::regrasp:
    case CarryPhase::relocalize:
      return CarryPhaseKind::recovery;
    case CarryPhase::safe_stop:
    case CarryPhase::failed:
      return CarryPhaseKind::stop;
    default:
      return CarryPhaseKind::nominal;
  }
}

const char* to_string(CarryFailure failure) {
  switch (failure) {
    case CarryFailure::none:
      return "none";
    case CarryFailure::canceled:
      return "canceled";
    case CarryFailure::device_error:
      return "device_error";
    case CarryFailure::no_partner:
      return "no_partner";
    case CarryFailure::approach_failed:
      return "approach_failed";
    case CarryFailure::grasp_failed:
      return "grasp_failed";
    case CarryFailure::not_lifted:
      return "not_lifted";
    case CarryFailure::lift_failed:
      return "lift_failed";
    case CarryFailure::grip_lost:
      return "grip_lost";
    case CarryFailure::tracking_lost:
      return "tracking_lost";
    case CarryFailure::partner_lost:
      return "partner_lost";
    case CarryFailure::release_failed:
      return "release_failed";
    case CarryFailure::stalled:
      return "stalled";
  }
  return "unknown";
}

const char* to_string(CarryPhaseKind kind) {
  switch (kind) {
    case CarryPhaseKind::nominal:
      return "nominal";
    case CarryPhaseKind::recovery:
      return "recovery";
    case CarryPhaseKind::stop:
      return "stop";
  }
  return "unknown";
}

bool is_terminal(CarryPhase phase) { return phase == CarryPhase::done || phase == CarryPhase::failed; }

bool holds_table(CarryPhase phase) {
  return phase == CarryPhase::wait_lift || phase == CarryPhase::lift || phase == CarryPhase::follow ||
         phase == CarryPhase::lower;
}

const char* to_string(GraspStage stage) {
  switch (stage) {
    case GraspStage::realign:
      return "realign";
    case GraspStage::above:
      return "above";
    case GraspStage::reach:
      return "reach";
    case GraspStage::close:
      return "close";
  }
  return "unknown";
}

CarryState initial_carry_state(const CarryParams& params, double t_s) {
  CarryState state;
  state.phase = params.wait_for_partner ? CarryPhase::wait_partner : CarryPhase::approach;
  state.phase_start_s = t_s;
  return state;
}

namespace {

// Phases whose control needs a current table pose, so a tracking loss interrupts them.
bool needs_tracking(CarryPhase phase) {
  return phase == CarryPhase::approach || phase == CarryPhase::grasp || phase == CarryPhase::wait_lift ||
         phase == CarryPhase::follow || phase == CarryPhase::regrasp;
}

void enter(CarryState& state, CarryPhase next, double t_s) {
  state.phase = next;
  state.phase_start_s = t_s;
  state.lowered_since_s = -1;
  // A regrasp lets go and realigns first; a first grasp starts above the grasp points.
  if (next == CarryPhase::grasp) state.grasp_stage = GraspStage::above;
  if (next == CarryPhase::regrasp) state.grasp_stage = GraspStage::realign;
}

void fail(CarryState& state, CarryFailure cause, const char* reason, double t_s) {
  state.failure = reason;
  state.failure_cause = cause;
  enter(state, CarryPhase::safe_stop, t_s);
}

}  // namespace

bool step_carry(CarryState& state, const CarryObservations& obs, const CarryParams& params) {
  const CarryPhase before = state.phase;
  if (is_terminal(before)) return false;
  const double in_phase_s = obs.t_s - state.phase_start_s;
  auto timed_out = [&](double limit_s) { return in_phase_s > limit_s; };

  if (obs.device_error && before != CarryPhase::safe_stop) {
    fail(state, CarryFailure::device_error, "a device reported an error", obs.t_s);
    return true;
  }
  if (obs.cancel_requested && before != CarryPhase::safe_stop) {
    state.canceled = true;
    fail(state, CarryFailure::canceled, "canceled by the user", obs.t_s);
    return true;
  }
  // Losing the grip while the table is held is checked before tracking: regrasping
  // realigns to the table anyway.
  if (!holds_table(before) || obs.partner_present || state.partner_seen_s < 0) {
    state.partner_seen_s = obs.t_s;
  } else if (obs.t_s - state.partner_seen_s > params.partner_lost_s) {
    fail(state, CarryFailure::partner_lost, "the partner let go of the table and left", obs.t_s);
    return true;
  }
  if (holds_table(before) && obs.grip_lost) {
    if (before == CarryPhase::lower) {
      // Setting the table down anyway: its end is on the floor, so let go.
      enter(state, CarryPhase::release, obs.t_s);
    } else if (state.regrasps >= params.max_regrasps) {
      fail(state, CarryFailure::grip_lost, "grip lost too often", obs.t_s);
    } else {
      ++state.regrasps;
      enter(state, CarryPhase::regrasp, obs.t_s);
    }
    return true;
  }
  if (needs_tracking(before) && obs.tracking_lost) {
    state.interrupted = before;
    enter(state, CarryPhase::relocalize, obs.t_s);
    return true;
  }

  switch (before) {
    case CarryPhase::wait_partner:
      if (obs.partner_ready)
        enter(state, CarryPhase::approach, obs.t_s);
      else if (timed_out(params.partner_timeout_s))
        fail(state, CarryFailure::no_partner, "no partner appeared", obs.t_s);
      break;
    case CarryPhase::approach:
      if (obs.table_tracked && obs.base_aligned)
        enter(state, CarryPhase::grasp, obs.t_s);
      else if (timed_out(params.approach_timeout_s))
        fail(state, CarryFailure::approach_failed, "approach pose not reached", obs.t_s);
      break;
    case CarryPhase::grasp:
      if (obs.hands_at_grasp && obs.grippers_closed)
        enter(state, CarryPhase::wait_lift, obs.t_s);
      else if (timed_out(params.grasp_timeout_s))
        fail(state, CarryFailure::grasp_failed, "grasp not reached", obs.t_s);
      break;
    case CarryPhase::wait_lift:
      if (obs.table_lifted)
        enter(state, CarryPhase::lift, obs.t_s);
      else if (timed_out(params.wait_lift_timeout_s))
        fail(state, CarryFailure::not_lifted, "the human never lifted the table", obs.t_s);
      break;
    case CarryPhase::lift:
      if (obs.lift_complete)
        enter(state, CarryPhase::follow, obs.t_s);
      else if (timed_out(params.lift_timeout_s))
        fail(state, CarryFailure::lift_failed, "lift not completed", obs.t_s);
      break;
    case CarryPhase::follow:
      if (obs.base_moving || state.headway_s < state.phase_start_s) state.headway_s = obs.t_s;
      if (!obs.table_lifted)
        enter(state, CarryPhase::lower, obs.t_s);
      else if (obs.t_s - state.headway_s > params.stall_s)
        fail(state, CarryFailure::stalled, "stalled: the table held up without headway", obs.t_s);
      break;
    case CarryPhase::lower:
      // The human may have only held the table too low: a lift before the table has
      // settled resumes the carry instead of releasing it.
      if (obs.table_lifted) {
        enter(state, CarryPhase::lift, obs.t_s);
      } else if (obs.lower_complete) {
        if (state.lowered_since_s < 0) state.lowered_since_s = obs.t_s;
        if (obs.t_s - state.lowered_since_s >= params.settle_s) enter(state, CarryPhase::release, obs.t_s);
      }
      break;
    case CarryPhase::release:
      if (obs.grippers_open)
        enter(state, CarryPhase::done, obs.t_s);
      else if (timed_out(params.release_timeout_s))
        fail(state, CarryFailure::release_failed, "grippers did not open", obs.t_s);
      break;
    case CarryPhase::regrasp:
      if (obs.table_tracked && obs.hands_at_grasp && obs.grippers_closed)
        enter(state, CarryPhase::wait_lift, obs.t_s);
      else if (timed_out(params.approach_timeout_s))
        fail(state, CarryFailure::grasp_failed, "regrasp failed", obs.t_s);
      break;
    case CarryPhase::relocalize:
      if (obs.table_tracked && !obs.tracking_lost)
        enter(state, state.interrupted, obs.t_s);
      else if (timed_out(params.relocalize_timeout_s))
        fail(state, CarryFailure::tracking_lost, "table lost and not found again", obs.t_s);
      break;
    case CarryPhase::safe_stop:
      // Safe means: base stopped, table lowered, grippers open; the control side
      // reports the last two through the same observations as a nominal release.
      if ((obs.lower_complete && obs.grippers_open) || timed_out(params.release_timeout_s))
        enter(state, CarryPhase::failed, obs.t_s);
      break;
    case CarryPhase::done:
    case CarryPhase::failed:
      break;
  }
  return state.phase != before;
}

bool step_grasp(CarryState& state, const GraspProgress& progress) {
  const GraspStage before = state.grasp_stage;
  const bool reached = progress.hands_at_target && progress.trunk_at_height;
  switch (before) {
    case GraspStage::realign:
      if (progress.grippers_open && progress.base_aligned && progress.hands_at_target)
        state.grasp_stage = GraspStage::above;
      break;
    case GraspStage::above:
      if (reached) state.grasp_stage = GraspStage::reach;
      break;
    case GraspStage::reach:
      if (reached) state.grasp_stage = GraspStage::close;
      break;
    case GraspStage::close:
      break;
  }
  return state.grasp_stage != before;
}

}  // namespace cocarry
