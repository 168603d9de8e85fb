#include "tests/core/people/people_score.hpp"

#include <algorithm>
#include <ctime>

namespace cocarry::people::score {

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

void Result::add(const Result& r) {
  frames += r.frames;
  legs.add(r.legs);
  trunks.add(r.trunks);
  people.add(r.people);
  for (const auto& [k, v] : r.negatives) negatives[k].first += v.first, negatives[k].second += v.second;
  for (const auto& [k, v] : r.trunk_negatives)
    trunk_negatives[k].first += v.first, trunk_negatives[k].second += v.second;
  partner_id_switches += r.partner_id_switches;
  partner_losses += r.partner_losses;
  id_switches += r.id_switches;
  losses += r.losses;
  partner_tracked_fraction += r.partner_tracked_fraction;
  false_starts += r.false_starts;
  start_delay_s = std::max(start_delay_s, r.start_delay_s);
  cost_ms.insert(cost_ms.end(), r.cost_ms.begin(), r.cost_ms.end());
  cpu_cost_ms.insert(cpu_cost_ms.end(), r.cpu_cost_ms.begin(), r.cpu_cost_ms.end());
  for (const auto& [k, v] : r.missed_legs) missed_legs[k] += v;
  for (const auto& [k, v] : r.missed_trunks) missed_trunks[k] += v;
}

synth::Tag segment_tag(const Segment& s, const std::vector<synth::Tag>& tags) {
  std::map<std::pair<int, int>, int> votes;
  for (int i = s.first; i <= s.last; ++i) ++votes[{static_cast<int>(tags[i].label), tags[i].owner}];
  auto best = std::max_element(votes.begin(), votes.end(),
                               [](const auto& a, const auto& b) { return a.second < b.second; });
  return {static_cast<Label>(best->first.first), best->first.second};
}

namespace {

// One classifier on the segments of one scan: hits and misses (by reject reason) on the
// segments of class `positive`, acceptances per class among the others.
template <class Classify>
void score_classifier(const std::vector<Segment>& segments, const std::vector<synth::Tag>& tags,
                      Label positive, Classify classify, Counts& counts,
                      std::map<std::string, std::pair<long, long>>& negatives,
                      std::map<std::string, long>& missed) {
  for (const Segment& s : segments) {
    const synth::Tag tag = segment_tag(s, tags);
    const RejectReason reason = classify(s.features);
    const bool accepted = reason == RejectReason::none;
    if (tag.label == positive) {
      accepted ? ++counts.tp : ++counts.fn;
      if (!accepted) ++missed[to_string(reason)];
    } else {
      if (accepted) ++counts.fp;
      auto& neg = negatives[label_name(tag.label)];
      neg.first += accepted;
      ++neg.second;
    }
  }
}

}  // namespace

void SequenceScorer::score_segments(const std::vector<Segment>& segments, const std::vector<synth::Tag>& tags,
                                    double angle_increment_rad, const LegClassifierParams& params,
                                    Result& r) const {
  score_classifier(
      segments, tags, Label::leg,
      [&](const SegmentFeatures& f) { return classify_leg(f, angle_increment_rad, params); }, r.legs,
      r.negatives, r.missed_legs);
}

void SequenceScorer::score_trunk_segments(const std::vector<Segment>& segments,
                                          const std::vector<synth::Tag>& tags, double angle_increment_rad,
                                          const TrunkClassifierParams& params, Result& r) const {
  score_classifier(
      segments, tags, Label::trunk,
      [&](const SegmentFeatures& f) { return classify_trunk(f, angle_increment_rad, params); }, r.trunks,
      r.trunk_negatives, r.missed_trunks);
}

void SequenceScorer::score_people(const std::vector<synth::PersonTruth>& people,
                                  const std::vector<PersonTrack>& tracks, Result& r) {
  const std::vector<int> match = synth::match_people(people, tracks, match_radius_m_);
  int confirmed = 0;
  for (const PersonTrack& t : tracks) confirmed += t.confirmed;
  int matched_visible = 0, matched_hidden = 0;
  for (std::size_t i = 0; i < people.size(); ++i) {
    const synth::PersonTruth& p = people[i];
    const bool partner = p.id == partner_id_;
    if (match[i] >= 0) {
      p.visible() ? ++matched_visible : ++matched_hidden;
      auto it = last_match_.find(p.id);
      if (it != last_match_.end() && it->second != match[i]) {
        ++r.id_switches;
        if (partner) ++r.partner_id_switches;
      }
      auto owner = owner_of_.emplace(match[i], p.id).first;
      if (owner->second != p.id && last_match_.count(p.id) == 0) {
        // A track that followed someone else now follows this person: a swap.
        ++r.id_switches;
        if (partner) ++r.partner_id_switches;
      }
      last_match_[p.id] = match[i];
    }
    if (p.visible()) {
      if (match[i] < 0) ++r.people.fn;
      if (partner) {
        ++partner_visible_;
        partner_matched_ += match[i] >= 0;
      }
    }
  }
  // A person is "lost" when their last matched track no longer exists while they are
  // still in view (leaving the field of view is not a loss).
  for (auto& [id, track_id] : last_match_) {
    if (track_id < 0) continue;
    const auto truth =
        std::find_if(people.begin(), people.end(), [&](const synth::PersonTruth& p) { return p.id == id; });
    if (truth == people.end() || !truth->visible()) continue;
    const bool alive =
        std::any_of(tracks.begin(), tracks.end(), [&](const PersonTrack& t) { return t.id == track_id; });
    if (!alive) {
      ++r.losses;
      if (id == partner_id_) ++r.partner_losses;
      track_id = -1;
    }
  }
  r.people.tp += matched_visible;
  r.people.fp += confirmed - matched_visible - matched_hidden;
}

void SequenceScorer::finish(Result& r) const {
  r.partner_tracked_fraction = partner_visible_ ? double(partner_matched_) / partner_visible_ : 0.0;
}

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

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

}  // namespace cocarry::people::score
