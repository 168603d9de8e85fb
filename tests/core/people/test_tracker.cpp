// PersonTracker on rendered scan sequences, and the carry task's start condition.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "core/people/partner_region.hpp"
#include "core/people/person_tracker.hpp"
#include "tests/core/people/scenarios.hpp"

namespace cocarry::people {
namespace {

synth::Scenario scenario(const std::string& name) {
  for (const synth::Scenario& s : synth::standard_scenarios())
    if (s.name == name) return s;
  throw std::runtime_error("no scenario " + name);
}

PeopleInput input_of(const synth::Frame& f) {
  PeopleInput in;
  in.base_scan = &f.base_scan;
  in.chest_scan = &f.chest_scan;
  in.odometry = f.odometry;
  in.T_base_base_laser = synth::kT_base_base_laser;
  in.T_base_chest_laser = synth::kT_base_chest_laser;
  return in;
}

struct Continuity {
  std::map<int, std::set<int>> track_ids;  // person -> confirmed track ids matched
  std::map<int, int> visible, matched;     // person -> frames
};

Continuity run(const synth::Scenario& s, unsigned seed, double skip_first_s = 0.5) {
  PersonTracker tracker;
  PeopleOutput out;
  std::mt19937 rng(seed);
  synth::Frame f;
  Continuity c;
  for (int k = 0; k < synth::frame_count(s); ++k) {
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
    const std::vector<int> match = synth::match_people(f.people, out.tracks, 0.5);
    for (std::size_t i = 0; i < f.people.size(); ++i) {
      const int id = f.people[i].id;
      if (match[i] >= 0) c.track_ids[id].insert(match[i]);
      if (f.stamp_s < skip_first_s || !f.people[i].visible()) continue;
      ++c.visible[id];
      c.matched[id] += match[i] >= 0;
    }
  }
  return c;
}

TEST(PersonTracker, FollowsTwoPeopleThroughACrossingWithoutSwapping) {
  const synth::Scenario s = scenario("crossing");
  for (unsigned seed : {1u, 2u, 3u}) {
    const Continuity c = run(s, seed);
    for (int id : {1, 2}) {
      ASSERT_GT(c.visible.at(id), 30) << "seed " << seed;
      EXPECT_GE(static_cast<double>(c.matched.at(id)) / c.visible.at(id), 0.9)
          << "person " << id << " seed " << seed;
    }
    // The partner (in front, never occluded) keeps one track id throughout.
    EXPECT_EQ(c.track_ids.at(1).size(), 1u) << "seed " << seed;
    // No track ever followed both people.
    for (int t : c.track_ids.at(1)) EXPECT_EQ(c.track_ids.at(2).count(t), 0u) << "seed " << seed;
  }
}

TEST(PersonTracker, KeepsThePartnerWhileCarryingPastPassersBy) {
  const synth::Scenario s = scenario("carry_straight");
  const Continuity c = run(s, 7);
  EXPECT_EQ(c.track_ids.at(1).size(), 1u);
  EXPECT_GE(static_cast<double>(c.matched.at(1)) / c.visible.at(1), 0.97);
}

TEST(PersonTracker, HardNegativesAloneGiveNoConfirmedTrack) {
  synth::Scenario s = scenario("carry_straight");
  s.people.clear();
  s.square_table_legs = true;
  PersonTracker tracker;
  PeopleOutput out;
  std::mt19937 rng(3);
  synth::Frame f;
  int confirmed_frames = 0, leg_detections = 0;
  for (int k = 0; k < synth::frame_count(s); ++k) {
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
    leg_detections += static_cast<int>(out.legs_odom_m.size());
    for (const PersonTrack& t : out.tracks) confirmed_frames += t.confirmed;
  }
  EXPECT_EQ(confirmed_frames, 0);
  // Fragments of walls and disks occasionally pass as a single leg (measured ~0.1 per
  // scan); what matters is that they never pair up into a confirmed person.
  EXPECT_LT(leg_detections, synth::frame_count(s) / 4);
}

TEST(PersonTracker, EstimatesPositionAndVelocityInTheOdometryFrame) {
  // The robot drives and turns while a person walks at a known velocity.
  synth::Scenario s;
  s.duration_s = 6;
  s.robot_path = {{{0.0, 0.0}, {1.0, 0.0}, {1.5, 0.8}}, 0.4, 0.0};
  s.T_world_table = Eigen::Translation2d(-3.0, -3.0) * Eigen::Rotation2Dd(0.0);  // out of the way
  s.people.push_back({1, {{{3.5, -1.5}, {3.5, 3.5}}, 0.8, 0.0}, 0.055});
  s.T_odom_world = Eigen::Translation2d(-2.0, 1.0) * Eigen::Rotation2Dd(0.5);
  PersonTracker tracker;
  PeopleOutput out;
  std::mt19937 rng(5);
  synth::Frame f;
  int checked = 0;
  for (int k = 0; k < synth::frame_count(s); ++k) {
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
    if (f.stamp_s < 1.5) continue;
    const std::vector<int> match = synth::match_people(f.people, out.tracks, 0.5);
    ASSERT_GE(match[0], 0) << "t = " << f.stamp_s;
    for (const PersonTrack& t : out.tracks) {
      if (t.id != match[0]) continue;
      ++checked;
      EXPECT_LT((t.position_m - f.people[0].position_m).norm(), 0.15) << "t = " << f.stamp_s;
      EXPECT_LT((t.velocity_m_s - f.people[0].velocity_m_s).norm(), 0.4) << "t = " << f.stamp_s;
      EXPECT_NEAR(f.people[0].velocity_m_s.norm(), 0.8, 1e-6);
      EXPECT_GT(t.confidence, 0.5);
      EXPECT_GT(t.covariance(0, 0), 0.0);
      EXPECT_LT(t.covariance(0, 0), 0.05);
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(PersonTracker, DropsATrackHalfASecondAfterThePersonVanishes) {
  synth::Scenario s;
  s.duration_s = 4;
  s.robot_path = {{{0.0, 0.0}}, 0.0, 0.0};
  s.T_world_table = Eigen::Translation2d(-3.0, -3.0) * Eigen::Rotation2Dd(0.0);
  s.people.push_back({1, {{{2.0, 0.5}}, 0.0, 0.0}, 0.055});
  PersonTracker tracker;
  PeopleOutput out;
  std::mt19937 rng(1);
  synth::Frame f;
  for (int k = 0; k < 30; ++k) {  // 2 s standing
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
  }
  ASSERT_EQ(out.tracks.size(), 1u);
  EXPECT_TRUE(out.tracks[0].confirmed);
  const int id = out.tracks[0].id;
  s.people.clear();
  double gone_at = -1;
  for (int k = 30; k < 60; ++k) {
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
    if (out.tracks.empty() && gone_at < 0) gone_at = f.stamp_s;
    if (!out.tracks.empty()) {
      EXPECT_EQ(out.tracks[0].id, id);
    }
  }
  const double vanished_at = 29 / s.rate_hz;
  EXPECT_GT(gone_at - vanished_at, 0.45);
  EXPECT_LT(gone_at - vanished_at, 0.6);
}

TEST(PersonTracker, IsDeterministicForASeed) {
  const synth::Scenario s = scenario("approach");
  auto final_tracks = [&](unsigned seed) {
    PersonTracker tracker;
    PeopleOutput out;
    std::mt19937 rng(seed);
    synth::Frame f;
    for (int k = 0; k < synth::frame_count(s); ++k) {
      synth::render_frame(s, k, rng, f);
      tracker.update(input_of(f), out);
    }
    return out.tracks;
  };
  const auto a = final_tracks(9), b = final_tracks(9);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].position_m, b[i].position_m);
  }
}

TEST(PersonTracker, WorksWithEitherLaserMissing) {
  const synth::Scenario s = scenario("crossing");
  PersonTracker base_only, chest_only;
  PeopleOutput out_base, out_chest;
  std::mt19937 rng(6);
  synth::Frame f;
  int base_confirmed = 0, chest_tracks = 0;
  for (int k = 0; k < synth::frame_count(s); ++k) {
    synth::render_frame(s, k, rng, f);
    PeopleInput in = input_of(f);
    in.chest_scan = nullptr;
    base_only.update(in, out_base);
    in = input_of(f);
    in.base_scan = nullptr;
    chest_only.update(in, out_chest);
    for (const PersonTrack& t : out_base.tracks) base_confirmed += t.confirmed;
    chest_tracks += static_cast<int>(out_chest.tracks.size());
    EXPECT_EQ(out_chest.stamp_s, f.stamp_s);
  }
  // Legs alone track both people most of the time; trunks alone never start a person
  // (a tall pillar would look the same).
  EXPECT_GT(base_confirmed, synth::frame_count(s));
  EXPECT_EQ(chest_tracks, 0);
}

TEST(PersonTracker, RejectsBadParams) {
  PersonTrackerParams p;
  p.max_unseen_s = 0;
  EXPECT_THROW(PersonTracker{p}, std::invalid_argument);
  p = {};
  p.confirm_confidence = 1.5;
  try {
    PersonTracker t(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("confirm_confidence"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos);
  }
}

PersonTrack track_at(double x, double y, bool confirmed = true, double speed = 0.0) {
  PersonTrack t;
  t.id = 7;
  t.position_m = {x, y};
  t.velocity_m_s = {speed, 0.0};
  t.confidence = 0.9;
  t.confirmed = confirmed;
  return t;
}

TEST(PartnerRegion, FindsOnlyAConfirmedStandingPersonBeyondTheFarEnd) {
  // Table at (2, 1) turned by 90 degrees: its far (+x) end points to +y in odometry.
  const Eigen::Isometry2d T_odom_table =
      Eigen::Translation2d(2.0, 1.0) * Eigen::Rotation2Dd(std::numbers::pi / 2);
  const auto found = find_partner_at_far_side({track_at(2.1, 1.0 + 0.5 + 0.4)}, T_odom_table);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->track_id, 7);
  EXPECT_NEAR(found->distance_to_table_edge_m, 0.4, 1e-9);
  EXPECT_NEAR(found->position_table_m.y(), -0.1, 1e-9);
  // Robot's end, beside the table, too far out, unconfirmed, walking fast: nobody.
  EXPECT_FALSE(find_partner_at_far_side({track_at(2.0, 1.0 - 0.9)}, T_odom_table));
  EXPECT_FALSE(find_partner_at_far_side({track_at(2.0 + 0.9, 1.0)}, T_odom_table));
  EXPECT_FALSE(find_partner_at_far_side({track_at(2.0, 1.0 + 0.5 + 1.2)}, T_odom_table));
  EXPECT_FALSE(find_partner_at_far_side({track_at(2.0, 1.9, false)}, T_odom_table));
  EXPECT_FALSE(find_partner_at_far_side({track_at(2.0, 1.9, true, 1.4)}, T_odom_table));
  // Of two, the one closer to the table.
  std::vector<PersonTrack> two = {track_at(2.0, 2.3), track_at(2.0, 1.8)};
  two[1].id = 8;
  EXPECT_EQ(find_partner_at_far_side(two, T_odom_table)->track_id, 8);
  PartnerRegionParams bad;
  bad.depth_m = 0;
  EXPECT_THROW(find_partner_at_far_side({}, T_odom_table, bad), std::invalid_argument);
}

TEST(PartnerRegion, TaskDoesNotStartWithoutAPersonAndStartsWhenOneArrives) {
  const synth::Scenario s = scenario("approach");
  PersonTracker tracker;
  PeopleOutput out;
  std::mt19937 rng(4);
  synth::Frame f;
  double arrived_at = -1, started_at = -1;
  for (int k = 0; k < synth::frame_count(s); ++k) {
    synth::render_frame(s, k, rng, f);
    tracker.update(input_of(f), out);
    const Eigen::Vector2d q = f.T_odom_table.inverse() * f.people[0].position_m;
    // Inside the region, with a margin for the track's error.
    const bool there = q.x() > 0.5 - 0.2 && q.x() < 1.5 + 0.2 && std::abs(q.y()) < 0.6 + 0.2;
    if (there && arrived_at < 0) arrived_at = f.stamp_s;
    const bool start = find_partner_at_far_side(out.tracks, f.T_odom_table).has_value();
    if (start && started_at < 0) started_at = f.stamp_s;
    if (!there) {
      EXPECT_FALSE(start) << "t = " << f.stamp_s;
    }
  }
  ASSERT_GT(arrived_at, 0);
  ASSERT_GT(started_at, 0);
  // Confirmation plus the velocity estimate settling below the standing threshold.
  EXPECT_LT(started_at - arrived_at, 1.5);
}

}  // namespace
}  // namespace cocarry::people
