#pragma once
// Test-only scoring of person detection and tracking against ground truth, shared by
// bench_people (synthetic and rendered scans) and the tests: leg classifier rates per
// segment, person precision / recall per frame (confirmed tracks vs people in view),
// and track continuity (ID switches, track losses), for the partner and for everyone.

#include <map>
#include <string>
#include <vector>

#include "core/people/person_tracker.hpp"
#include "tests/core/people/scenarios.hpp"

namespace cocarry::people::score {

const char* label_name(synth::Label label);

struct Counts {
  long tp = 0, fp = 0, fn = 0;
  double precision() const { return tp + fp ? double(tp) / double(tp + fp) : 1.0; }
  double recall() const { return tp + fn ? double(tp) / double(tp + fn) : 1.0; }
  void add(const Counts& o) { tp += o.tp, fp += o.fp, fn += o.fn; }
};

struct Result {
  std::string name;
  int frames = 0;
  Counts legs, trunks, people;
  std::map<std::string, std::pair<long, long>> negatives;        // class -> (accepted as leg, segments)
  std::map<std::string, std::pair<long, long>> trunk_negatives;  // class -> (accepted as trunk, segments)
  int partner_id_switches = 0, partner_losses = 0, id_switches = 0, losses = 0;
  double partner_tracked_fraction = 0;  // visible frames with the partner matched
  int false_starts = 0;
  double start_delay_s = -1;                  // after the partner's true arrival; -1 = never / n.a.
  std::map<std::string, long> missed_legs;    // reject reason -> leg segments
  std::map<std::string, long> missed_trunks;  // reject reason -> trunk segments
  std::vector<double> cost_ms;                // wall time per update
  std::vector<double> cpu_cost_ms;            // this thread's CPU time per update (no preemption)
  // Adds another run's counts (partner_tracked_fraction is summed: divide afterwards).
  void add(const Result& other);
};

// Majority label of the beams of a segment.
synth::Tag segment_tag(const Segment& segment, const std::vector<synth::Tag>& beam_tags);

// Scores one sequence frame by frame.
class SequenceScorer {
 public:
  // match_radius_m: a confirmed track within this distance of a person is a detection.
  explicit SequenceScorer(int partner_id, double match_radius_m = 0.5)
      : partner_id_(partner_id), match_radius_m_(match_radius_m) {}
  // The leg classifier on every base-laser segment of this frame against the beams' labels.
  void score_segments(const std::vector<Segment>& segments, const std::vector<synth::Tag>& beam_tags,
                      double angle_increment_rad, const LegClassifierParams& params, Result& r) const;
  // The trunk classifier on every chest-laser segment of this frame.
  void score_trunk_segments(const std::vector<Segment>& segments, const std::vector<synth::Tag>& beam_tags,
                            double angle_increment_rad, const TrunkClassifierParams& params, Result& r) const;
  // Confirmed tracks against the people of this frame (people in view are to be found;
  // others count neither as hits nor as misses); ID switches and losses.
  void score_people(const std::vector<synth::PersonTruth>& people, const std::vector<PersonTrack>& tracks,
                    Result& r);
  // Sets r.partner_tracked_fraction for the frames seen so far.
  void finish(Result& r) const;

 private:
  int partner_id_;
  double match_radius_m_;
  std::map<int, int> last_match_;  // person -> track id (-1: lost)
  std::map<int, int> owner_of_;    // track id -> first person it matched
  int partner_visible_ = 0, partner_matched_ = 0;
};

double thread_cpu_ms();

struct CostStats {
  double mean = 0, median = 0, p99 = 0, max = 0;
};
CostStats stats(std::vector<double> values);

}  // namespace cocarry::people::score
