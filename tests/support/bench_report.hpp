#pragma once
// The Google Benchmark programs' console output: counters as plain numbers in their units.
// The library's console reporter shows every counter in its "human readable" form (2000 fps
// becomes "2k/s", 830 x real time "830"), which reads as a different figure than the README
// quotes; JSON and CSV output (--benchmark_format) are left as the library writes them.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace cocarry::testing {

class PlainCountersReporter : public benchmark::ConsoleReporter {
 public:
  // Not tabular: the counters are no columns of their own. Colour on a terminal only.
  PlainCountersReporter() : ConsoleReporter(isatty(fileno(stdout)) ? OO_Color : OO_None) {}

 protected:
  // The counters go after the times, as "name=value[unit]"; a rate is per second ("/s")
  // unless its name already says so (fps, ..._per_s, ..._factor).
  void PrintRunData(const Run& run) override {
    Run plain = run;
    std::string text;
    for (const auto& [name, counter] : run.counters) {
      const double v = counter.value;
      char buf[64];
      std::snprintf(buf, sizeof buf, v >= 100 || v <= -100 ? "%.1f" : "%.3f", v);
      const std::string_view n = name;
      const bool says_rate = n.ends_with("fps") || n.ends_with("_per_s") || n.ends_with("_factor");
      const char* unit = "";
      if ((counter.flags & benchmark::Counter::kIsRate) && !says_rate)
        unit = (counter.flags & benchmark::Counter::kInvert) ? " s" : "/s";
      text += " " + name + "=" + buf + unit;
    }
    plain.counters.clear();
    plain.report_label = text.empty()
                             ? run.report_label
                             : text.substr(1) + (run.report_label.empty() ? "" : " " + run.report_label);
    benchmark::ConsoleReporter::PrintRunData(plain);
  }
};

// True when the command line asks for another output format than the console's.
inline bool other_benchmark_format(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::string_view a = argv[i];
        a.starts_with("--benchmark_format=") && a != "--benchmark_format=console")
      return true;
  return false;
}

// Runs the registered benchmarks, on the console through `console` (a PlainCountersReporter
// or one derived from it).
inline void run_benchmarks(int argc, char** argv, benchmark::BenchmarkReporter& console) {
  if (other_benchmark_format(argc, argv))
    benchmark::RunSpecifiedBenchmarks();
  else
    benchmark::RunSpecifiedBenchmarks(&console);
}

}  // namespace cocarry::testing
