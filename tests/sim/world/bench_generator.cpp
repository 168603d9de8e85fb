// Generated parcours and populations of partners with the ideal passive partner: how
// often the generator draws again, how long it takes, and how the ideal partner fares
// with the paper human and with the varied population.
//   build/bin/bench_generator [parcours per difficulty, default 30] [--random-table]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "hw/robot/urdf_loader.hpp"
#include "sim/world/parcours_generator.hpp"
#include "sim/world/population.hpp"
#include "tests/support/robot_files.hpp"

namespace {

using namespace cocarry::sim;
using Clock = std::chrono::steady_clock;

struct Tally {
  int trials = 0, successes = 0, with_collisions = 0, gave_up = 0;
  std::vector<double> goal_s;
  void add(const PassiveTrialResult& r) {
    ++trials;
    successes += r.success && r.collisions == 0;
    with_collisions += r.collisions > 0;
    gave_up += r.human_gave_up;
    if (r.goal_time_s > 0) goal_s.push_back(r.goal_time_s);
  }
  void print(const char* what) {
    std::sort(goal_s.begin(), goal_s.end());
    auto q = [&](double f) {
      return goal_s.empty() ? -1.0 : goal_s[std::min(goal_s.size() - 1, std::size_t(f * goal_s.size()))];
    };
    std::printf(
        "  %-22s %3d/%3d carried, %2d with collisions, %2d gave up; goal median %5.1f s, p90 %5.1f s\n", what,
        successes, trials, with_collisions, gave_up, q(0.5), q(0.9));
  }
};

}  // namespace

int main(int argc, char** argv) {
  int n = 30;
  ParcoursGeneratorParams params;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf(
          "usage: bench_generator [N] [--random-table]\n\n"
          "The varied population of partners with the ideal passive partner on parcours 1 and 2, then\n"
          "generated parcours per difficulty (layouts drawn, redrawn, infeasible, and why).\n\n"
          "options:\n"
          "  N               seeds per population and difficulty (default 30)\n"
          "  --random-table  generated rooms with a random table each (default: the paper's)\n"
          "  --help          show this help\n");
      return 0;
    }
    if (std::strcmp(argv[i], "--random-table") == 0) {
      params.random_table = true;
    } else if (const int v = std::atoi(argv[i]); v >= 1 && std::to_string(v) == argv[i]) {
      n = v;
    } else {
      std::fprintf(stderr, "bench_generator: unknown argument '%s' (try --help)\n", argv[i]);
      return 2;
    }
  }
  const cocarry::hw::RobotDescription robot = cocarry::testing::load_cosero();
  for (const char* name : {"parcours1", "parcours2"}) {
    Tally varied;
    for (int seed = 1; seed <= n; ++seed) {
      WorldParams w;
      w.seed = static_cast<std::uint64_t>(seed);
      w.human = sample_human(Population::varied, w.seed);
      varied.add(run_passive_trial(load_builtin_parcours(name), robot, w));
    }
    std::printf("%s:\n", name);
    varied.print("varied population");
  }
  for (Difficulty d : {Difficulty::easy, Difficulty::paper, Difficulty::hard}) {
    int attempts = 0, redraws = 0, infeasible = 0;
    std::map<std::string, int> reasons;
    double generate_s = 0;
    Tally paper, varied;
    for (int seed = 1; seed <= n; ++seed) {
      const auto t0 = Clock::now();
      const GeneratedParcours g = generate_parcours(robot, static_cast<std::uint64_t>(seed), d, params);
      generate_s += std::chrono::duration<double>(Clock::now() - t0).count();
      attempts += g.attempts;
      redraws += g.layout_redraws;
      infeasible += g.infeasible;
      for (const std::string& r : g.rejections)
        ++reasons[r.substr(0, r.find(':') == std::string::npos ? r.size() : r.find(':'))];
      paper.add(g.trial);
      WorldParams w;
      w.seed = static_cast<std::uint64_t>(seed);
      w.human = sample_human(Population::varied, w.seed);
      varied.add(run_passive_trial(g.parcours, robot, w));
    }
    std::printf(
        "generated:%s%s, %d parcours: %d layouts drawn (%.2f per parcours: %d redrawn before simulation, %d "
        "infeasible), %.0f ms per parcours\n",
        to_string(d), params.random_table ? " with random tables" : "", n, attempts, double(attempts) / n,
        redraws, infeasible, 1e3 * generate_s / n);
    for (const auto& [reason, count] : reasons) std::printf("    redrawn: %-28s %d\n", reason.c_str(), count);
    paper.print("paper human");
    varied.print("varied population");
  }
}
