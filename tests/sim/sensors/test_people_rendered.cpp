// The person tracker on scans rendered from the simulated world (guide, passers-by,
// table legs, obstacle disks, the robot's own links) through the real laser renderer.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "core/people/partner_region.hpp"
#include "core/people/person_tracker.hpp"
#include "tests/core/people/people_score.hpp"
#include "tests/sim/sensors/people_scenes.hpp"

namespace cocarry::sim::testing {
namespace {

using people::synth::PersonTruth;

struct Tracked {
  people::score::Result score;
  std::map<int, std::set<int>> track_ids;  // person -> confirmed track ids matched to them
  std::map<int, int> visible_frames, matched_frames;
  std::vector<double> partner_found_s;  // stamps at which the start condition held
  double guide_arrived_s = -1;          // first stamp with the guide standing at the table
  int collisions = 0;                   // the scene's passers-by must keep clear of robot and table
};

Tracked track(const std::string& scene_name, std::uint64_t seed) {
  const PeopleScene scene = rendered_people_scene(scene_name);
  PeopleSceneRun run(scene, seed);
  people::PersonTracker tracker;
  people::PeopleOutput out;
  people::score::SequenceScorer scorer(kGuideId);
  Tracked t;
  while (run.next()) {
    tracker.update(run.input(), out);
    scorer.score_people(run.people(), out.tracks, t.score);
    const std::vector<int> match = people::synth::match_people(run.people(), out.tracks, 0.5);
    for (std::size_t i = 0; i < run.people().size(); ++i) {
      const PersonTruth& p = run.people()[i];
      if (match[i] >= 0) t.track_ids[p.id].insert(match[i]);
      if (!p.visible()) continue;
      ++t.visible_frames[p.id];
      t.matched_frames[p.id] += match[i] >= 0;
    }
    // The start condition on the standing table's pose (the truth stands in for the
    // robot's table tracker, which is not under test here).
    if (people::find_partner_at_far_side(out.tracks, run.T_odom_table()))
      t.partner_found_s.push_back(run.stamp_s());
    if (t.guide_arrived_s < 0 && run.world().human_arrived()) t.guide_arrived_s = run.stamp_s();
  }
  scorer.finish(t.score);
  t.collisions = run.world().collision_count();
  return t;
}

TEST(PeopleRendered, FollowsTheWalkingGuideThroughACrossingWithoutAPartnerIdSwitch) {
  // The guide walks in and stops at the table; one passer-by crosses between robot and
  // guide (occluding them), another walks past behind.
  const Tracked t = track("rendered_wait", 1);
  EXPECT_EQ(t.score.partner_id_switches, 0);
  EXPECT_EQ(t.score.partner_losses, 0);
  ASSERT_EQ(t.track_ids.count(kGuideId), 1u);
  EXPECT_EQ(t.track_ids.at(kGuideId).size(), 1u) << "one track id for the guide all along";
  EXPECT_GE(t.score.partner_tracked_fraction, 0.9);
  // Both passers-by are seen and tracked, each by a track of its own.
  for (int id : {2, 3}) {
    ASSERT_GT(t.visible_frames.count(id), 0u) << "passer-by " << id << " never in view";
    EXPECT_GE(double(t.matched_frames.at(id)) / t.visible_frames.at(id), 0.7) << "passer-by " << id;
    ASSERT_EQ(t.track_ids.count(id), 1u) << "passer-by " << id << " never tracked";
    for (int track_id : t.track_ids.at(id)) EXPECT_EQ(t.track_ids.at(kGuideId).count(track_id), 0u);
  }
  EXPECT_GE(t.score.people.precision(), 0.95);
  EXPECT_GE(t.score.people.recall(), 0.9);
  EXPECT_EQ(t.collisions, 0);
}

TEST(PeopleRendered, TwoPassersByCrossingInFrontOfTheGuideKeepTheirTracks) {
  const Tracked t = track("rendered_crossing", 2);
  EXPECT_EQ(t.score.partner_id_switches, 0);
  ASSERT_EQ(t.track_ids.count(kGuideId), 1u);
  EXPECT_EQ(t.track_ids.at(kGuideId).size(), 1u);
  EXPECT_GE(t.score.people.precision(), 0.95);
  EXPECT_GE(t.score.people.recall(), 0.9);
  EXPECT_EQ(t.collisions, 0);
}

TEST(PeopleRendered, KeepsThePartnerThroughACarryWithPassersBy) {
  // Parcours 1 carried to the goal by an ideal follower: the carried table's legs stand
  // right in front of the base laser, passers-by cross ahead and walk past the other way.
  const Tracked t = track("rendered_carry", 4);
  EXPECT_EQ(t.score.partner_id_switches, 0);
  EXPECT_EQ(t.score.partner_losses, 0);
  ASSERT_EQ(t.track_ids.count(kGuideId), 1u);
  EXPECT_EQ(t.track_ids.at(kGuideId).size(), 1u);
  EXPECT_GE(t.score.partner_tracked_fraction, 0.95);
  EXPECT_GE(t.score.people.precision(), 0.95);
  EXPECT_GE(t.score.people.recall(), 0.9);
  EXPECT_EQ(t.collisions, 0);
}

TEST(PeopleRendered, StartConditionWaitsForTheGuideToArrive) {
  const Tracked t = track("rendered_wait", 3);
  ASSERT_GT(t.guide_arrived_s, 0);
  ASSERT_FALSE(t.partner_found_s.empty()) << "the guide standing at the table was never found";
  // Nobody at the far side before the guide has walked up and stopped there ...
  EXPECT_GE(t.partner_found_s.front(), t.guide_arrived_s - 0.2);
  // ... and found soon after (confirmation takes a few scans, the velocity estimate
  // must settle below the region's speed limit).
  EXPECT_LT(t.partner_found_s.front(), t.guide_arrived_s + 2.0);
}

}  // namespace
}  // namespace cocarry::sim::testing
