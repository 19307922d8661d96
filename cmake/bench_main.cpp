// SPDX-License-Identifier: BSD-3-Clause
// main() for ignav's Google Benchmark binaries. Benchmarks come in pairs named BM_<What>_Ours and
// BM_<What>_<Peer>; after the run this prints, per pair and argument, the ratio ours/peer of the
// median (or single) real time, the number that survives a change of machine.
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

namespace {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) {
        failed_ = true;
        continue;
      }
      const bool aggregate = run.run_type == Run::RT_Aggregate;
      if (aggregate && run.aggregate_name != "median") continue;
      const std::string name = run.run_name.str();  // e.g. BM_So3Exp_Ours/1000
      const auto first = name.find('_');
      const auto second = name.find('_', first + 1);
      if (first == std::string::npos || second == std::string::npos) continue;
      const auto slash = name.find('/', second);
      const std::string what = name.substr(first + 1, second - first - 1) + (slash == std::string::npos ? "" : name.substr(slash));
      const std::string who = name.substr(second + 1, slash == std::string::npos ? std::string::npos : slash - second - 1);
      auto& slot = who == "Ours" ? ours_[what] : peers_[what];
      if (aggregate || slot.second.empty()) slot = {run.GetAdjustedRealTime(), who};
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-40s %-16s %10s\n", "benchmark", "peer", "ours/peer");
    for (const auto& [what, ours] : ours_) {
      const auto peer = peers_.find(what);
      if (peer == peers_.end()) continue;
      std::printf("%-40s %-16s %10.3f\n", what.c_str(), peer->second.second.c_str(), ours.first / peer->second.first);
    }
  }
  [[nodiscard]] bool failed() const { return failed_; }

 private:
  std::map<std::string, std::pair<double, std::string>> ours_;
  std::map<std::string, std::pair<double, std::string>> peers_;
  bool failed_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return reporter.failed() ? 1 : 0;  // a benchmark whose answer was wrong fails the run
}
