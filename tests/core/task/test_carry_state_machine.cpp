#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "core/task/carry_state_machine.hpp"

namespace cocarry {
namespace {

struct TransitionCase {
  const char* name;
  CarryPhase from;
  std::function<void(CarryObservations&)> observe;
  double seconds_in_phase;
  CarryPhase expected;
  CarryFailure cause = CarryFailure::none;  // the verdict recorded with it
};

class CarryTransitions : public ::testing::TestWithParam<TransitionCase> {};

TEST_P(CarryTransitions, FollowsTable) {
  const TransitionCase& c = GetParam();
  CarryParams params;
  CarryState state;
  state.phase = c.from;
  state.phase_start_s = 100.0;
  state.interrupted = CarryPhase::follow;
  CarryObservations obs;
  obs.t_s = 100.0 + c.seconds_in_phase;
  c.observe(obs);
  const bool changed = step_carry(state, obs, params);
  EXPECT_EQ(to_string(state.phase), std::string(to_string(c.expected))) << c.name;
  EXPECT_EQ(changed, c.from != c.expected) << c.name;
  EXPECT_STREQ(to_string(state.failure_cause), to_string(c.cause)) << c.name;
  EXPECT_EQ(state.failure.empty(), c.cause == CarryFailure::none) << c.name;
}

using O = CarryObservations;
const std::vector<TransitionCase> kCases = {
    {"partner appears", CarryPhase::wait_partner, [](O& o) { o.partner_ready = true; }, 1,
     CarryPhase::approach},
    {"no partner yet", CarryPhase::wait_partner, [](O&) {}, 5, CarryPhase::wait_partner},
    {"no partner ever", CarryPhase::wait_partner, [](O&) {}, 500, CarryPhase::safe_stop,
     CarryFailure::no_partner},
    {"aligned to tracked table", CarryPhase::approach, [](O& o) { o.table_tracked = o.base_aligned = true; },
     3, CarryPhase::grasp},
    {"aligned but table not tracked", CarryPhase::approach, [](O& o) { o.base_aligned = true; }, 3,
     CarryPhase::approach},
    {"approach tracking lost", CarryPhase::approach, [](O& o) { o.tracking_lost = true; }, 3,
     CarryPhase::relocalize},
    {"grasped", CarryPhase::grasp, [](O& o) { o.hands_at_grasp = o.grippers_closed = true; }, 2,
     CarryPhase::wait_lift},
    {"grippers closed on nothing reachable", CarryPhase::grasp, [](O& o) { o.grippers_closed = true; }, 2,
     CarryPhase::grasp},
    {"grasp timeout", CarryPhase::grasp, [](O&) {}, 60, CarryPhase::safe_stop, CarryFailure::grasp_failed},
    {"human lifts", CarryPhase::wait_lift, [](O& o) { o.table_lifted = true; }, 4, CarryPhase::lift},
    {"lift complete", CarryPhase::lift, [](O& o) { o.table_lifted = o.lift_complete = true; }, 2,
     CarryPhase::follow},
    {"following", CarryPhase::follow, [](O& o) { o.table_lifted = true; }, 20, CarryPhase::follow},
    {"human lowers", CarryPhase::follow, [](O&) {}, 20, CarryPhase::lower},
    {"grip lost while following", CarryPhase::follow, [](O& o) { o.table_lifted = o.grip_lost = true; }, 20,
     CarryPhase::regrasp},
    {"grip lost while lowering", CarryPhase::lower, [](O& o) { o.grip_lost = true; }, 0.5,
     CarryPhase::release},
    {"lowered but not settled", CarryPhase::lower, [](O& o) { o.lower_complete = true; }, 0.5,
     CarryPhase::lower},
    {"held too low, lifted again", CarryPhase::lower, [](O& o) { o.table_lifted = true; }, 0.5,
     CarryPhase::lift},
    {"released", CarryPhase::release, [](O& o) { o.grippers_open = true; }, 1, CarryPhase::done},
    {"regrasped", CarryPhase::regrasp,
     [](O& o) { o.table_tracked = o.hands_at_grasp = o.grippers_closed = true; }, 5, CarryPhase::wait_lift},
    {"relocalized resumes", CarryPhase::relocalize, [](O& o) { o.table_tracked = true; }, 1,
     CarryPhase::follow},
    {"relocalize timeout", CarryPhase::relocalize, [](O&) {}, 30, CarryPhase::safe_stop,
     CarryFailure::tracking_lost},
    {"approach timeout", CarryPhase::approach, [](O&) {}, 200, CarryPhase::safe_stop,
     CarryFailure::approach_failed},
    {"never lifted", CarryPhase::wait_lift, [](O&) {}, 500, CarryPhase::safe_stop, CarryFailure::not_lifted},
    {"lift timeout", CarryPhase::lift, [](O& o) { o.table_lifted = true; }, 100, CarryPhase::safe_stop,
     CarryFailure::lift_failed},
    {"release timeout", CarryPhase::release, [](O&) {}, 100, CarryPhase::safe_stop,
     CarryFailure::release_failed},
    {"device error", CarryPhase::follow, [](O& o) { o.table_lifted = o.device_error = true; }, 1,
     CarryPhase::safe_stop, CarryFailure::device_error},
    {"cancel", CarryPhase::follow, [](O& o) { o.table_lifted = o.cancel_requested = true; }, 1,
     CarryPhase::safe_stop, CarryFailure::canceled},
    {"safe stop reached", CarryPhase::safe_stop, [](O& o) { o.lower_complete = o.grippers_open = true; }, 1,
     CarryPhase::failed},
    {"done stays done", CarryPhase::done, [](O& o) { o.grip_lost = o.cancel_requested = true; }, 1,
     CarryPhase::done},
};

void PrintTo(const TransitionCase& c, std::ostream* os) { *os << c.name; }

// Named by the case ("partner appears" -> partner_appears): stable test names across
// builds (the default printer dumps the struct's bytes, pointers included).
std::string case_name(const ::testing::TestParamInfo<TransitionCase>& info) {
  std::string name = info.param.name;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Table, CarryTransitions, ::testing::ValuesIn(kCases), case_name);

TEST(CarryStateMachine, RegraspsAreBounded) {
  CarryParams params;
  params.max_regrasps = 2;
  CarryState state = initial_carry_state(params, 0);
  CarryObservations obs;
  obs.grip_lost = true;
  obs.table_lifted = true;
  for (int i = 0; i < 3; ++i) {
    state.phase = CarryPhase::follow;
    step_carry(state, obs, params);
  }
  EXPECT_EQ(state.phase, CarryPhase::safe_stop);
  EXPECT_EQ(state.regrasps, 2);
  EXPECT_EQ(state.failure, "grip lost too often");
  EXPECT_EQ(state.failure_cause, CarryFailure::grip_lost);
}

TEST(CarryStateMachine, ReleasesOnlyAfterTheTableSettledDown) {
  CarryParams params;
  params.settle_s = 2.0;
  CarryState state;
  state.phase = CarryPhase::lower;
  state.phase_start_s = 0;
  CarryObservations obs;
  obs.partner_present = true;
  // Lowering the robot's end takes a while; the settle time counts from its end.
  for (double t = 0; t < 10.0; t += 0.1) {
    obs.t_s = t;
    obs.lower_complete = t >= 3.0;
    step_carry(state, obs, params);
    if (state.phase == CarryPhase::release) break;
  }
  EXPECT_EQ(state.phase, CarryPhase::release);
  EXPECT_NEAR(state.phase_start_s, 5.0, 0.11);
}

TEST(CarryStateMachine, LiftDuringSettleResumesTheCarry) {
  CarryParams params;
  CarryState state;
  state.phase = CarryPhase::lower;
  CarryObservations obs;
  obs.partner_present = true;
  obs.lower_complete = true;
  obs.t_s = 1.0;
  step_carry(state, obs, params);
  obs.t_s = 1.0 + 0.5 * params.settle_s;
  obs.table_lifted = true;
  step_carry(state, obs, params);
  EXPECT_EQ(state.phase, CarryPhase::lift);
  EXPECT_LT(state.lowered_since_s, 0.0);
}

TEST(CarryStateMachine, PartnerGoneFromAHeldTableIsUnrecoverable) {
  CarryParams params;
  params.partner_lost_s = 2.0;
  CarryState state;
  state.phase = CarryPhase::follow;
  CarryObservations obs;
  obs.table_lifted = true;
  obs.partner_present = true;
  double t = 0;
  for (; t < 10.0; t += 0.1) {
    obs.t_s = t;
    // Present at first, missed now and then (as a laser tracker does), then gone at 5 s.
    obs.partner_present = t < 5.0 && static_cast<int>(t * 10) % 7 != 0;
    step_carry(state, obs, params);
    if (state.phase != CarryPhase::follow) break;
  }
  EXPECT_EQ(state.phase, CarryPhase::safe_stop);
  EXPECT_EQ(state.failure, "the partner let go of the table and left");
  EXPECT_EQ(state.failure_cause, CarryFailure::partner_lost);
  EXPECT_NEAR(t, 7.0, 0.15);  // 2 s after the last sighting
  // Not holding the table (approach, regrasp ...), nobody is needed there.
  CarryState approach;
  approach.phase = CarryPhase::regrasp;
  approach.phase_start_s = 0;
  CarryObservations none;
  for (double s = 0; s < 5.0; s += 0.1) {
    none.t_s = s;
    step_carry(approach, none, params);
  }
  EXPECT_EQ(approach.phase, CarryPhase::regrasp);
}

TEST(CarryStateMachine, AStalledCarryEndsSafelyWithItsCause) {
  CarryParams params;
  params.stall_s = 20.0;
  auto follow_for = [&](double seconds, auto moving) {
    CarryState state;
    state.phase = CarryPhase::follow;
    state.phase_start_s = 10.0;
    CarryObservations obs;
    obs.table_lifted = obs.partner_present = true;
    double t = 10.0;
    for (; t < 10.0 + seconds; t += 0.01) {
      obs.t_s = t;
      obs.base_moving = moving(t);
      step_carry(state, obs, params);
      if (state.phase != CarryPhase::follow) break;
    }
    return std::make_pair(state, t);
  };
  // Pauses of up to 15 s between stretches of walking are no stall.
  const auto [walking, t_walking] = follow_for(100.0, [](double t) { return std::fmod(t, 17.0) < 2.0; });
  EXPECT_EQ(walking.phase, CarryPhase::follow);
  // Held up without headway from 30 s on: failed 20 s later.
  const auto [stalled, t_stalled] = follow_for(100.0, [](double t) { return t < 30.0; });
  EXPECT_EQ(stalled.phase, CarryPhase::safe_stop);
  EXPECT_EQ(stalled.failure_cause, CarryFailure::stalled);
  EXPECT_NEAR(t_stalled, 50.0, 0.02);
}

TEST(CarryStateMachine, GraspStagesAdvanceOnlyWhenHandsAndTrunkReachTheirTargets) {
  CarryParams params;
  CarryState state;
  state.phase = CarryPhase::approach;
  CarryObservations obs;
  obs.t_s = 1.0;
  obs.table_tracked = obs.base_aligned = true;
  ASSERT_TRUE(step_carry(state, obs, params));
  ASSERT_EQ(state.phase, CarryPhase::grasp);
  EXPECT_EQ(state.grasp_stage, GraspStage::above);  // a first grasp starts above the grasp points
  GraspProgress progress{.grippers_open = true, .base_aligned = true, .hands_at_target = true};
  EXPECT_FALSE(step_grasp(state, progress)) << "the trunk is not at the grasp height yet";
  progress.trunk_at_height = true;
  EXPECT_TRUE(step_grasp(state, progress));
  EXPECT_EQ(state.grasp_stage, GraspStage::reach);
  progress.hands_at_target = false;
  EXPECT_FALSE(step_grasp(state, progress));
  progress.hands_at_target = true;
  EXPECT_TRUE(step_grasp(state, progress));
  EXPECT_EQ(state.grasp_stage, GraspStage::close);
  EXPECT_FALSE(step_grasp(state, progress)) << "close is the last stage";

  // A lost grip: the regrasp lets go and realigns first, and needs open grippers for that.
  state.phase = CarryPhase::follow;
  obs.grip_lost = true;
  ASSERT_TRUE(step_carry(state, obs, params));
  ASSERT_EQ(state.phase, CarryPhase::regrasp);
  EXPECT_EQ(state.grasp_stage, GraspStage::realign);
  progress = {.grippers_open = false, .base_aligned = true, .hands_at_target = true, .trunk_at_height = true};
  EXPECT_FALSE(step_grasp(state, progress));
  progress.grippers_open = true;
  progress.base_aligned = false;
  EXPECT_FALSE(step_grasp(state, progress));
  progress.base_aligned = true;
  EXPECT_TRUE(step_grasp(state, progress));
  EXPECT_EQ(state.grasp_stage, GraspStage::above);
}

TEST(CarryStateMachine, StartsWithoutPartnerWhenConfigured) {
  CarryParams params;
  params.wait_for_partner = false;
  EXPECT_EQ(initial_carry_state(params, 3.0).phase, CarryPhase::approach);
  params.wait_for_partner = true;
  EXPECT_EQ(initial_carry_state(params, 3.0).phase, CarryPhase::wait_partner);
}

}  // namespace
}  // namespace cocarry
