// bench_people: person detection and tracking on scan sequences (issue 9), on two kinds
// of scans:
//   - synthetic: the standard scenarios of tests/core/people/scenarios.hpp (partner
//     approaching the table, carrying straight and around a turn with passers-by, two
//     people crossing), drawn by the 2-D scan synthesiser;
//   - rendered: scenes of the simulated World (tests/sim/sensors/people_scenes.hpp: the
//     guide walking in, passers-by crossing between robot and guide, a whole carry of
//     parcours 1 with passers-by; table legs, obstacle disks, walls and the robot's own
//     links as hard negatives) rendered through WorldScene and the real LaserRenderer
//     (S300 + chest laser, with range noise).
// For every scenario it runs the PersonTracker and prints:
//   - leg classifier rates per segment (precision, recall, false acceptances per
//     hard-negative class);
//   - person detection precision and recall per frame (confirmed tracks vs visible
//     people, matched within 0.5 m);
//   - track continuity: ID switches and track losses, for the partner and for everyone;
//   - the start condition (partner at the far side of a standing table): false starts
//     and the delay after the partner arrived;
//   - cost per scan pair (tracker update only, rendering excluded): wall time and the
//     thread's CPU time (the target is judged on CPU time, which preemption on a shared
//     machine does not inflate), mean / median / p99 / max.
// Targets (issue 9), for each kind: precision >= 0.95, recall >= 0.9, no partner ID
// switch, < 0.5 ms per scan pair.
//
// Usage: bench_people [--json] [--seed N] [--repeat N] [--rendered-repeat N] [--trace SCENE]
// (--trace: per scan pair of one rendered scene, its people and tracks on stderr.)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/people/partner_region.hpp"
#include "core/people/person_tracker.hpp"
#include "tests/core/people/people_score.hpp"
#include "tests/core/people/scenarios.hpp"
#include "tests/sim/sensors/people_scenes.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::people;
using score::CostStats;
using score::Result;
using score::stats;

// Times one tracker update (wall and thread CPU time).
void timed_update(PersonTracker& tracker, const PeopleInput& in, PeopleOutput& out, Result& r) {
  const double c0 = score::thread_cpu_ms();
  const auto t0 = std::chrono::steady_clock::now();
  tracker.update(in, out);
  const auto t1 = std::chrono::steady_clock::now();
  r.cpu_cost_ms.push_back(score::thread_cpu_ms() - c0);
  r.cost_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
}

// The start condition against the truth, for a standing table.
class StartScorer {
 public:
  explicit StartScorer(int partner_id) : partner_id_(partner_id) {}
  void score(double stamp_s, const Eigen::Isometry2d& T_odom_table,
             const std::vector<synth::PersonTruth>& people, const std::vector<PersonTrack>& tracks,
             Result& r) {
    const Eigen::Isometry2d T_table_odom = T_odom_table.inverse();
    bool truly_there = false;
    for (const synth::PersonTruth& p : people) {
      if (p.id != partner_id_) continue;
      const Eigen::Vector2d q = T_table_odom * p.position_m;
      truly_there = q.x() > 0.5 && q.x() < 1.5 && std::abs(q.y()) < 0.6 && p.velocity_m_s.norm() < 0.05;
    }
    if (truly_there && arrival_s_ < 0) arrival_s_ = stamp_s;
    const auto found = find_partner_at_far_side(tracks, T_odom_table, region_);
    if (found && !truly_there && arrival_s_ < 0) {
      bool anyone_there = false;
      for (const synth::PersonTruth& p : people) {
        const Eigen::Vector2d q = T_table_odom * p.position_m;
        anyone_there |= q.x() > 0.4 && q.x() < 1.6 && std::abs(q.y()) < 0.7;
      }
      if (!anyone_there) ++r.false_starts;  // nobody near the far side at all
    }
    if (found && arrival_s_ >= 0 && r.start_delay_s < 0) r.start_delay_s = stamp_s - arrival_s_;
  }

 private:
  int partner_id_;
  double arrival_s_ = -1;
  PartnerRegionParams region_;
};

Result run_synthetic(const synth::Scenario& sc, unsigned seed) {
  Result r;
  r.name = sc.name;
  std::mt19937 rng(seed);
  PersonTracker tracker;
  PeopleOutput out;
  tracker.reserve_output(out);
  synth::Frame f;
  const int n = synth::frame_count(sc);
  r.frames = n;
  score::SequenceScorer scorer(sc.partner_id);
  StartScorer start(sc.partner_id);
  for (int k = 0; k < n; ++k) {
    synth::render_frame(sc, k, rng, f);
    PeopleInput in;
    in.base_scan = &f.base_scan;
    in.chest_scan = &f.chest_scan;
    in.odometry = f.odometry;
    in.T_base_base_laser = synth::kT_base_base_laser;
    in.T_base_chest_laser = synth::kT_base_chest_laser;
    timed_update(tracker, in, out, r);
    scorer.score_segments(tracker.base_segments().segments, f.base_tags, f.base_scan.angle_increment_rad,
                          tracker.params().legs, r);
    scorer.score_trunk_segments(tracker.chest_segments().segments, f.chest_tags,
                                f.chest_scan.angle_increment_rad, tracker.params().trunks, r);
    scorer.score_people(f.people, out.tracks, r);
    if (!sc.table_carried) start.score(f.stamp_s, f.T_odom_table, f.people, out.tracks, r);
  }
  scorer.finish(r);
  return r;
}

// --trace SCENE: one line per scan pair with the truth and the confirmed tracks (stderr).
std::string g_trace;

void trace_frame(double t_s, const std::vector<synth::PersonTruth>& people,
                 const std::vector<PersonTrack>& tracks) {
  std::fprintf(stderr, "%7.2f |", t_s);
  for (const synth::PersonTruth& p : people)
    std::fprintf(stderr, " p%d (%.2f %.2f) legs %d trunk %d%s |", p.id, p.position_m.x(), p.position_m.y(),
                 p.leg_beams, p.trunk_beams, p.visible() ? "" : " hidden");
  for (const PersonTrack& t : tracks) {
    double nearest = 1e9;
    for (const synth::PersonTruth& p : people)
      nearest = std::min(nearest, (p.position_m - t.position_m).norm());
    std::fprintf(stderr, " %s%d (%.2f %.2f) v %.2f legs %d%s%s c %.2f%s", t.confirmed ? "T" : "t", t.id,
                 t.position_m.x(), t.position_m.y(), t.velocity_m_s.norm(), t.legs_this_cycle,
                 t.trunk_this_cycle ? " +trunk" : "", t.occluded ? " occluded" : "", t.confidence,
                 t.confirmed && nearest > 0.5 ? " FALSE" : "");
  }
  std::fprintf(stderr, "\n");
}

Result run_rendered(const sim::testing::PeopleScene& scene, unsigned seed) {
  Result r;
  r.name = scene.name;
  PersonTracker tracker;
  PeopleOutput out;
  tracker.reserve_output(out);
  sim::testing::PeopleSceneRun run(scene, seed);
  score::SequenceScorer scorer(sim::testing::kGuideId);
  StartScorer start(sim::testing::kGuideId);
  while (run.next()) {
    ++r.frames;
    timed_update(tracker, run.input(), out, r);
    scorer.score_segments(tracker.base_segments().segments, run.base_tags(),
                          run.base_scan().angle_increment_rad, tracker.params().legs, r);
    scorer.score_trunk_segments(tracker.chest_segments().segments, run.chest_tags(),
                                run.chest_scan().angle_increment_rad, tracker.params().trunks, r);
    scorer.score_people(run.people(), out.tracks, r);
    if (g_trace == scene.name) trace_frame(run.stamp_s(), run.people(), out.tracks);
    if (!scene.carry) start.score(run.stamp_s(), run.T_odom_table(), run.people(), out.tracks, r);
  }
  scorer.finish(r);
  return r;
}

// Runs every scenario `repeat` times (seeds seed, seed + 1000, ...) and sums them up.
template <typename Scenario, typename Run>
std::vector<Result> run_all(const std::vector<Scenario>& scenarios, unsigned seed, int repeat, Run run) {
  std::vector<Result> results;
  for (const Scenario& sc : scenarios) {
    Result acc;
    for (int rep = 0; rep < repeat; ++rep) {
      Result r = run(sc, seed + 1000u * rep);
      if (rep == 0) {
        acc = std::move(r);
      } else {
        acc.add(r);
      }
    }
    acc.partner_tracked_fraction /= repeat;
    results.push_back(std::move(acc));
  }
  return results;
}

Result total_of(const std::vector<Result>& results) {
  Result total;
  total.name = "all";
  for (const Result& r : results) total.add(r);
  total.partner_tracked_fraction = 0;  // per scenario only
  total.start_delay_s = -1;
  return total;
}

bool passes(const Result& total) {
  // The cost target is judged on CPU time: on a shared machine wall time also counts
  // the time other processes held the core.
  return total.people.precision() >= 0.95 && total.people.recall() >= 0.9 && total.partner_id_switches == 0 &&
         stats(total.cpu_cost_ms).mean < 0.5;
}

nlohmann::json row_json(const Result& r) {
  nlohmann::json o;
  const CostStats c = stats(r.cost_ms);
  o["name"] = r.name;
  o["frames"] = r.frames;
  o["leg_precision"] = r.legs.precision();
  o["leg_recall"] = r.legs.recall();
  o["trunk_precision"] = r.trunks.precision();
  o["trunk_recall"] = r.trunks.recall();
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
  for (auto& [k, v] : r.missed_trunks) o["missed_trunk_segments"][k] = v;
  for (auto& [k, v] : r.negatives) o["negatives"][k] = {{"accepted_as_leg", v.first}, {"segments", v.second}};
  for (auto& [k, v] : r.trunk_negatives)
    o["trunk_negatives"][k] = {{"accepted_as_trunk", v.first}, {"segments", v.second}};
  return o;
}

nlohmann::json section_json(const std::vector<Result>& results, const Result& total) {
  nlohmann::json j;
  for (const Result& r : results) {
    nlohmann::json o = row_json(r);
    o["partner_tracked_fraction"] = r.partner_tracked_fraction;
    o["start_delay_s"] = r.start_delay_s;
    j["scenarios"].push_back(o);
  }
  j["total"] = row_json(total);
  j["pass"] = passes(total);
  return j;
}

void print_section(const char* title, const std::vector<Result>& results, const Result& total) {
  std::printf("\n%s\n", title);
  std::printf("%-18s %6s | %7s %7s | %7s %7s | %6s %6s %6s %6s | %7s %7s | %6s %6s %7s %7s\n", "scenario",
              "frames", "leg_P", "leg_R", "pers_P", "pers_R", "pIDsw", "pLost", "IDsw", "lost", "p_track",
              "start_s", "ms_avg", "ms_med", "ms_p99", "ms_max");
  for (const Result& r : results) {
    const CostStats c = stats(r.cost_ms);
    char start[16] = "n/a";  // only scenarios with a standing table have a start condition
    if (r.start_delay_s >= 0) std::snprintf(start, sizeof start, "%.2f", r.start_delay_s);
    std::printf(
        "%-18s %6d | %7.4f %7.4f | %7.4f %7.4f | %6d %6d %6d %6d | %7.3f %7s | %6.3f %6.3f %7.3f %7.3f\n",
        r.name.c_str(), r.frames, r.legs.precision(), r.legs.recall(), r.people.precision(),
        r.people.recall(), r.partner_id_switches, r.partner_losses, r.id_switches, r.losses,
        r.partner_tracked_fraction, start, c.mean, c.median, c.p99, c.max);
  }
  const CostStats cost = stats(total.cost_ms);
  std::printf("%-18s %6d | %7.4f %7.4f | %7.4f %7.4f | %6d %6d %6d %6d | %7s %7s | %6.3f %6.3f %7.3f %7.3f\n",
              "all", total.frames, total.legs.precision(), total.legs.recall(), total.people.precision(),
              total.people.recall(), total.partner_id_switches, total.partner_losses, total.id_switches,
              total.losses, "", "", cost.mean, cost.median, cost.p99, cost.max);
  std::printf("hard negatives accepted as legs (segments):");
  for (auto& [k, v] : total.negatives) std::printf("  %s %ld/%ld", k.c_str(), v.first, v.second);
  std::printf("\ntrunk classifier (chest laser segments): precision %.4f, recall %.4f; negatives accepted:",
              total.trunks.precision(), total.trunks.recall());
  for (auto& [k, v] : total.trunk_negatives) std::printf("  %s %ld/%ld", k.c_str(), v.first, v.second);
  std::printf("\ntrunk segments missed, by reject reason:");
  for (auto& [k, v] : total.missed_trunks) std::printf(" %s %ld", k.c_str(), v);
  std::printf("\nleg segments missed, by reject reason:");
  for (auto& [k, v] : total.missed_legs) std::printf(" %s %ld", k.c_str(), v);
  {
    // Slivers of one or two beams (occluded or far legs) carry no shape information;
    // the recall over segments the classifier can judge at all:
    const long slivers =
        total.missed_legs.count("too_few_points") ? total.missed_legs.at("too_few_points") : 0;
    score::Counts judged = total.legs;
    judged.fn -= slivers;
    std::printf("\nleg recall over segments of >= %d points: %.4f", PersonTrackerParams{}.legs.min_points,
                judged.recall());
  }
  const CostStats cpu = stats(total.cpu_cost_ms);
  std::printf("\nfalse starts (start condition true with nobody at the far side): %d\n", total.false_starts);
  std::printf("cost per scan pair, thread CPU time: mean %.3f ms, median %.3f, p99 %.3f, max %.3f\n",
              cpu.mean, cpu.median, cpu.p99, cpu.max);
}

void print_verdict(const char* kind, const Result& total) {
  std::printf(
      "%-9s person precision %.4f / >= 0.95, recall %.4f / >= 0.9, partner ID switches %d / 0, cost (thread "
      "CPU, mean) %.3f ms / < 0.5 ms per scan pair -> %s\n",
      kind, total.people.precision(), total.people.recall(), total.partner_id_switches,
      stats(total.cpu_cost_ms).mean, passes(total) ? "PASS" : "FAIL");
}

long parse_number(const char* text, const char* option, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (*text == '\0' || *end != '\0' || v < lo || v > hi) {
    std::fprintf(stderr, "bench_people: %s must be an integer in %ld..%ld, got '%s'\n", option, lo, hi, text);
    std::exit(2);
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  unsigned seed = 1;
  int repeat = 3, rendered_repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--json")) {
      json = true;
    } else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) {
      seed = static_cast<unsigned>(parse_number(argv[++i], "--seed", 0, 1000000));
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = static_cast<int>(parse_number(argv[++i], "--repeat", 1, 1000));
    } else if (!std::strcmp(argv[i], "--trace") && i + 1 < argc) {
      g_trace = argv[++i];
    } else if (!std::strcmp(argv[i], "--rendered-repeat") && i + 1 < argc) {
      rendered_repeat = static_cast<int>(parse_number(argv[++i], "--rendered-repeat", 1, 1000));
    } else if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::printf(
          "usage: bench_people [options]\n\n"
          "Leg/trunk detection and person tracking on synthetic and rendered laser scans: precision,\n"
          "recall, partner ID switches, track losses, CPU per scan pair.\n\n"
          "options:\n"
          "  --json               print the figures as JSON\n"
          "  --seed N             first seed of the synthetic scenarios (default 1)\n"
          "  --repeat N           seeds per synthetic scenario (default 3)\n"
          "  --rendered-repeat N  seeds per rendered scene (default 3)\n"
          "  --trace SCENE        print one rendered scene's tracks scan by scan\n"
          "  --help               show this help\n");
      return 0;
    } else {
      std::fprintf(stderr, "bench_people: unknown option '%s' (try --help)\n", argv[i]);
      return 2;
    }
  }
  if (!g_trace.empty()) {
    try {
      sim::testing::rendered_people_scene(g_trace);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "bench_people: --trace: %s\n", e.what());
      return 2;
    }
  }
  const std::vector<Result> synthetic = run_all(synth::standard_scenarios(), seed, repeat, run_synthetic);
  const Result synthetic_total = total_of(synthetic);
  const std::vector<Result> rendered =
      run_all(sim::testing::rendered_people_scenes(), seed, rendered_repeat, run_rendered);
  const Result rendered_total = total_of(rendered);

  if (json) {
    // The synthetic section keeps its original top-level keys; the rendered one is nested.
    nlohmann::json j = section_json(synthetic, synthetic_total);
    j["seed"] = seed;
    j["repeat"] = repeat;
    j["rendered"] = section_json(rendered, rendered_total);
    j["rendered"]["repeat"] = rendered_repeat;
    j["targets"] = {{"person_precision_min", 0.95},
                    {"person_recall_min", 0.9},
                    {"partner_id_switches_max", 0},
                    {"cpu_cost_ms_mean_max", 0.5}};
    j["pass_all"] = passes(synthetic_total) && passes(rendered_total);
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }

  std::printf(
      "bench_people: seed %u; synthetic: %d repetitions per scenario, rendered: %d (tracker update only "
      "is timed)\n",
      seed, repeat, rendered_repeat);
  std::printf(
      "P/R: precision/recall (legs per segment, persons per frame: confirmed tracks vs people in\n"
      "view within %.0f m, matched within 0.5 m); pIDsw/pLost: partner ID switches / track losses;\n"
      "p_track: partner's tracked fraction; start_s: start condition's delay after the partner\n"
      "stood still at the far side; ms_*: wall time per scan pair (CPU time below)\n",
      synth::kEvaluationRange_m);
  print_section("synthetic scans (2-D scan synthesiser, tests/core/people/scan_synth.hpp)", synthetic,
                synthetic_total);
  print_section("rendered scans (sim World -> WorldScene -> LaserRenderer: S300 + chest laser with noise)",
                rendered, rendered_total);
  std::printf("\ntarget vs measured:\n");
  print_verdict("synthetic", synthetic_total);
  print_verdict("rendered", rendered_total);
  return 0;
}
