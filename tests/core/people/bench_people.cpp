// bench_people: person detection and tracking on rendered scan sequences (issue 9).
//
// For every standard scenario (partner approaching the table, carrying straight and
// around a turn with passers-by, two people crossing) it renders base and chest scans,
// runs the PersonTracker and prints:
//   - leg classifier rates per segment (precision, recall, false acceptances per
//     hard-negative class);
//   - person detection precision and recall per frame (confirmed tracks vs visible
//     people, matched within 0.5 m);
//   - track continuity: ID switches and track losses, for the partner and for everyone;
//   - the start condition (partner at the far side of the table): false starts and the
//     delay after the partner arrived;
//   - cost per scan pair (tracker update only, rendering excluded): wall time and the
//     thread's CPU time (the target is judged on CPU time, which preemption on a shared
//     machine does not inflate), mean / median / p99 / max.
// Targets (issue 9): precision >= 0.95, recall >= 0.9, no partner ID switch,
// < 0.5 ms per scan pair.
//
// Usage: bench_people [--json] [--seed N] [--repeat N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/people/partner_region.hpp"
#include "core/people/person_tracker.hpp"
#include "tests/core/people/scenarios.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::people;
using synth::Label;

const char* label_name(Label l) {
  switch (l) {
    case Label::none:
      return "none";
    case Label::leg:
      return "leg";
    case Label::trunk:
      return "trunk";
    case Label::table_leg:
      return "table_leg";
    case Label::obstacle:
      return "obstacle";
    case Label::wall:
      return "wall";
    case Label::robot_part:
      return "robot_part";
    case Label::pillar:
      return "pillar";
  }
  return "?";
}

struct Counts {
  long tp = 0, fp = 0, fn = 0;
  double precision() const { return tp + fp ? double(tp) / double(tp + fp) : 1.0; }
  double recall() const { return tp + fn ? double(tp) / double(tp + fn) : 1.0; }
  void add(const Counts& o) { tp += o.tp, fp += o.fp, fn += o.fn; }
};

struct Result {
  std::string name;
  int frames = 0;
  Counts legs, people;
  std::map<std::string, std::pair<long, long>> negatives;  // class -> (accepted, segments)
  int partner_id_switches = 0, partner_losses = 0, id_switches = 0, losses = 0;
  double partner_tracked_fraction = 0;  // visible frames with the partner matched
  int false_starts = 0;
  double start_delay_s = -1;                // after the partner's true arrival; -1 = never / n.a.
  std::map<std::string, long> missed_legs;  // reject reason -> leg segments
  std::vector<double> cost_ms;              // wall time per update
  std::vector<double> cpu_cost_ms;          // this thread's CPU time per update (no preemption)
};

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Majority label of the beams of a segment.
synth::Tag segment_tag(const Segment& s, const std::vector<synth::Tag>& tags) {
  std::map<std::pair<int, int>, int> votes;
  for (int i = s.first; i <= s.last; ++i) ++votes[{static_cast<int>(tags[i].label), tags[i].owner}];
  auto best = std::max_element(votes.begin(), votes.end(),
                               [](const auto& a, const auto& b) { return a.second < b.second; });
  return {static_cast<Label>(best->first.first), best->first.second};
}

Result run(const synth::Scenario& sc, unsigned seed) {
  Result r;
  r.name = sc.name;
  std::mt19937 rng(seed);
  PersonTracker tracker;
  PeopleOutput out;
  tracker.reserve_output(out);
  synth::Frame f;
  const int n = synth::frame_count(sc);
  r.frames = n;
  std::map<int, int> last_match;  // person -> track id
  std::map<int, int> owner_of;    // track id -> first person it matched
  int partner_visible = 0, partner_matched = 0;
  double arrival_s = -1;
  PartnerRegionParams region;
  for (int k = 0; k < n; ++k) {
    synth::render_frame(sc, k, rng, f);
    PeopleInput in;
    in.base_scan = &f.base_scan;
    in.chest_scan = &f.chest_scan;
    in.odometry = f.odometry;
    in.T_base_base_laser = synth::kT_base_base_laser;
    in.T_base_chest_laser = synth::kT_base_chest_laser;
    const double c0 = thread_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    tracker.update(in, out);
    const auto t1 = std::chrono::steady_clock::now();
    r.cpu_cost_ms.push_back(thread_cpu_ms() - c0);
    r.cost_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());

    // Leg classifier per segment.
    const auto& segments = tracker.base_segments().segments;
    for (const Segment& s : segments) {
      const synth::Tag tag = segment_tag(s, f.base_tags);
      const RejectReason reason =
          classify_leg(s.features, f.base_scan.angle_increment_rad, tracker.params().legs);
      const bool leg = reason == RejectReason::none;
      if (tag.label == Label::leg) {
        leg ? ++r.legs.tp : ++r.legs.fn;
        if (!leg) ++r.missed_legs[to_string(reason)];
      } else {
        if (leg) ++r.legs.fp;
        auto& neg = r.negatives[label_name(tag.label)];
        neg.first += leg;
        ++neg.second;
      }
    }

    // People per frame: confirmed tracks vs visible people.
    const std::vector<int> match = synth::match_people(f.people, out.tracks, 0.5);
    int confirmed = 0;
    for (const PersonTrack& t : out.tracks) confirmed += t.confirmed;
    int matched_visible = 0, matched_hidden = 0;
    for (std::size_t i = 0; i < f.people.size(); ++i) {
      const synth::PersonTruth& p = f.people[i];
      const bool partner = p.id == sc.partner_id;
      if (match[i] >= 0) {
        p.visible() ? ++matched_visible : ++matched_hidden;
        auto it = last_match.find(p.id);
        if (it != last_match.end() && it->second != match[i]) {
          ++r.id_switches;
          if (partner) ++r.partner_id_switches;
        }
        auto owner = owner_of.emplace(match[i], p.id).first;
        if (owner->second != p.id && last_match.count(p.id) == 0) {
          // A track that followed someone else now follows this person: a swap.
          ++r.id_switches;
          if (partner) ++r.partner_id_switches;
        }
        last_match[p.id] = match[i];
      }
      if (p.visible()) {
        if (match[i] < 0) ++r.people.fn;
        if (partner) {
          ++partner_visible;
          partner_matched += match[i] >= 0;
        }
      }
    }
    // A person is "lost" when their last matched track no longer exists while they are
    // still in view (leaving the field of view is not a loss).
    for (auto& [id, track_id] : last_match) {
      if (track_id < 0) continue;
      const auto truth = std::find_if(f.people.begin(), f.people.end(),
                                      [&](const synth::PersonTruth& p) { return p.id == id; });
      if (truth == f.people.end() || !truth->visible()) continue;
      const bool alive = std::any_of(out.tracks.begin(), out.tracks.end(),
                                     [&](const PersonTrack& t) { return t.id == track_id; });
      if (!alive) {
        ++r.losses;
        if (id == sc.partner_id) ++r.partner_losses;
        track_id = -1;
      }
    }
    r.people.tp += matched_visible;
    r.people.fp += confirmed - matched_visible - matched_hidden;

    // Start condition against the truth (only for the standing table).
    if (!sc.table_carried) {
      const Eigen::Isometry2d T_table_world = f.T_odom_table.inverse();
      bool truly_there = false;
      for (const synth::PersonTruth& p : f.people) {
        if (p.id != sc.partner_id) continue;
        const Eigen::Vector2d q = T_table_world * p.position_m;
        truly_there = q.x() > 0.5 && q.x() < 1.5 && std::abs(q.y()) < 0.6 && p.velocity_m_s.norm() < 0.05;
      }
      if (truly_there && arrival_s < 0) arrival_s = f.stamp_s;
      const auto found = find_partner_at_far_side(out.tracks, f.T_odom_table, region);
      if (found && !truly_there && arrival_s < 0) {
        bool anyone_there = false;
        for (const synth::PersonTruth& p : f.people) {
          const Eigen::Vector2d q = T_table_world * p.position_m;
          anyone_there |= q.x() > 0.4 && q.x() < 1.6 && std::abs(q.y()) < 0.7;
        }
        if (!anyone_there) ++r.false_starts;  // nobody near the far side at all
      }
      if (found && arrival_s >= 0 && r.start_delay_s < 0) r.start_delay_s = f.stamp_s - arrival_s;
    }
  }
  r.partner_tracked_fraction = partner_visible ? double(partner_matched) / partner_visible : 0.0;
  return r;
}

struct CostStats {
  double mean = 0, median = 0, p99 = 0, max = 0;
};

CostStats stats(std::vector<double> v) {
  CostStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  s.median = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * v.size()))];
  s.max = v.back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  unsigned seed = 1;
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) {
      json = true;
    } else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) {
      seed = static_cast<unsigned>(std::strtoul(argv[++i], nullptr, 10));
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_people [--json] [--seed N] [--repeat N]\n");
      return 2;
    }
  }
  std::vector<Result> results;
  for (const synth::Scenario& sc : synth::standard_scenarios())
    for (int rep = 0; rep < repeat; ++rep) {
      Result r = run(sc, seed + 1000u * rep);
      if (rep == 0) {
        results.push_back(std::move(r));
        continue;
      }
      Result& acc = results.back();
      acc.frames += r.frames;
      acc.legs.add(r.legs);
      acc.people.add(r.people);
      for (auto& [k, v] : r.negatives) acc.negatives[k].first += v.first, acc.negatives[k].second += v.second;
      acc.partner_id_switches += r.partner_id_switches;
      acc.partner_losses += r.partner_losses;
      acc.id_switches += r.id_switches;
      acc.losses += r.losses;
      acc.partner_tracked_fraction += r.partner_tracked_fraction;
      acc.false_starts += r.false_starts;
      acc.start_delay_s = std::max(acc.start_delay_s, r.start_delay_s);
      acc.cost_ms.insert(acc.cost_ms.end(), r.cost_ms.begin(), r.cost_ms.end());
      acc.cpu_cost_ms.insert(acc.cpu_cost_ms.end(), r.cpu_cost_ms.begin(), r.cpu_cost_ms.end());
      for (auto& [k, v] : r.missed_legs) acc.missed_legs[k] += v;
    }
  for (Result& r : results) r.partner_tracked_fraction /= repeat;

  Result total;
  total.name = "all";
  for (const Result& r : results) {
    total.frames += r.frames;
    total.legs.add(r.legs);
    total.people.add(r.people);
    for (auto& [k, v] : r.negatives)
      total.negatives[k].first += v.first, total.negatives[k].second += v.second;
    total.partner_id_switches += r.partner_id_switches;
    total.partner_losses += r.partner_losses;
    total.id_switches += r.id_switches;
    total.losses += r.losses;
    total.false_starts += r.false_starts;
    total.cost_ms.insert(total.cost_ms.end(), r.cost_ms.begin(), r.cost_ms.end());
    total.cpu_cost_ms.insert(total.cpu_cost_ms.end(), r.cpu_cost_ms.begin(), r.cpu_cost_ms.end());
    for (auto& [k, v] : r.missed_legs) total.missed_legs[k] += v;
  }
  const CostStats cost = stats(total.cost_ms);
  const CostStats cpu = stats(total.cpu_cost_ms);
  // The cost target is judged on CPU time: on a shared machine wall time also counts
  // the time other processes held the core.
  const bool pass = total.people.precision() >= 0.95 && total.people.recall() >= 0.9 &&
                    total.partner_id_switches == 0 && cpu.mean < 0.5;

  if (json) {
    nlohmann::json j;
    j["seed"] = seed;
    j["repeat"] = repeat;
    auto row = [](const Result& r) {
      nlohmann::json o;
      const CostStats c = stats(r.cost_ms);
      o["name"] = r.name;
      o["frames"] = r.frames;
      o["leg_precision"] = r.legs.precision();
      o["leg_recall"] = r.legs.recall();
      o["person_precision"] = r.people.precision();
      o["person_recall"] = r.people.recall();
      o["partner_id_switches"] = r.partner_id_switches;
      o["partner_losses"] = r.partner_losses;
      o["id_switches"] = r.id_switches;
      o["track_losses"] = r.losses;
      o["false_starts"] = r.false_starts;
      o["cost_ms_mean"] = c.mean;
      o["cost_ms_median"] = c.median;
      o["cost_ms_p99"] = c.p99;
      o["cost_ms_max"] = c.max;
      const CostStats cc = stats(r.cpu_cost_ms);
      o["cpu_cost_ms_mean"] = cc.mean;
      o["cpu_cost_ms_median"] = cc.median;
      o["cpu_cost_ms_p99"] = cc.p99;
      o["cpu_cost_ms_max"] = cc.max;
      for (auto& [k, v] : r.missed_legs) o["missed_leg_segments"][k] = v;
      for (auto& [k, v] : r.negatives)
        o["negatives"][k] = {{"accepted_as_leg", v.first}, {"segments", v.second}};
      return o;
    };
    for (const Result& r : results) {
      nlohmann::json o = row(r);
      o["partner_tracked_fraction"] = r.partner_tracked_fraction;
      o["start_delay_s"] = r.start_delay_s;
      j["scenarios"].push_back(o);
    }
    j["total"] = row(total);
    j["targets"] = {{"person_precision_min", 0.95},
                    {"person_recall_min", 0.9},
                    {"partner_id_switches_max", 0},
                    {"cpu_cost_ms_mean_max", 0.5}};
    j["pass"] = pass;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }

  std::printf("bench_people: seed %u, %d repetitions per scenario (tracker update only is timed)\n", seed,
              repeat);
  std::printf(
      "P/R: precision/recall (legs per segment, persons per frame: confirmed tracks vs people in\n"
      "view within %.0f m); pIDsw/pLost: partner ID switches / track losses; p_track: partner's\n"
      "tracked fraction; start_s: start condition's delay after the partner stood still at the\n"
      "far side; ms_*: wall time per scan pair (CPU time below)\n\n",
      synth::kEvaluationRange_m);
  std::printf("%-15s %6s | %7s %7s | %7s %7s | %6s %6s %6s %6s | %7s %7s | %6s %6s %7s %7s\n", "scenario",
              "frames", "leg_P", "leg_R", "pers_P", "pers_R", "pIDsw", "pLost", "IDsw", "lost", "p_track",
              "start_s", "ms_avg", "ms_med", "ms_p99", "ms_max");
  for (const Result& r : results) {
    const CostStats c = stats(r.cost_ms);
    char start[16] = "n/a";  // only scenarios with a standing table have a start condition
    if (r.start_delay_s >= 0) std::snprintf(start, sizeof start, "%.2f", r.start_delay_s);
    std::printf(
        "%-15s %6d | %7.4f %7.4f | %7.4f %7.4f | %6d %6d %6d %6d | %7.3f %7s | %6.3f %6.3f %7.3f %7.3f\n",
        r.name.c_str(), r.frames, r.legs.precision(), r.legs.recall(), r.people.precision(),
        r.people.recall(), r.partner_id_switches, r.partner_losses, r.id_switches, r.losses,
        r.partner_tracked_fraction, start, c.mean, c.median, c.p99, c.max);
  }
  std::printf("%-15s %6d | %7.4f %7.4f | %7.4f %7.4f | %6d %6d %6d %6d | %7s %7s | %6.3f %6.3f %7.3f %7.3f\n",
              "all", total.frames, total.legs.precision(), total.legs.recall(), total.people.precision(),
              total.people.recall(), total.partner_id_switches, total.partner_losses, total.id_switches,
              total.losses, "", "", cost.mean, cost.median, cost.p99, cost.max);
  std::printf("\nhard negatives accepted as legs (segments):\n");
  for (auto& [k, v] : total.negatives)
    std::printf("  %-11s %6ld of %7ld  (%.4f)\n", k.c_str(), v.first, v.second,
                v.second ? double(v.first) / v.second : 0.0);
  std::printf("leg segments missed, by reject reason:");
  for (auto& [k, v] : total.missed_legs) std::printf(" %s %ld", k.c_str(), v);
  {
    // Slivers of one or two beams (occluded or far legs) carry no shape information;
    // the recall over segments the classifier can judge at all:
    const long slivers =
        total.missed_legs.count("too_few_points") ? total.missed_legs.at("too_few_points") : 0;
    Counts judged = total.legs;
    judged.fn -= slivers;
    std::printf("\nleg recall over segments of >= %d points: %.4f", PersonTrackerParams{}.legs.min_points,
                judged.recall());
  }
  std::printf("\nfalse starts (start condition true with nobody at the far side): %d\n", total.false_starts);
  std::printf("cost per scan pair, thread CPU time: mean %.3f ms, median %.3f, p99 %.3f, max %.3f\n",
              cpu.mean, cpu.median, cpu.p99, cpu.max);
  std::printf(
      "\ntarget vs measured: person precision %.4f / >= 0.95, recall %.4f / >= 0.9, partner ID "
      "switches %d / 0, cost (thread CPU, mean) %.3f ms / < 0.5 ms per scan pair -> %s\n",
      total.people.precision(), total.people.recall(), total.partner_id_switches, cpu.mean,
      pass ? "PASS" : "FAIL");
  return 0;
}
