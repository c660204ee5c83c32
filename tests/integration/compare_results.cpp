// Compares two results databases of `pretouch bench` the way two runs of one experiment must
// agree: every trial, iteration and probe row, without times and without the run that wrote it
// (ResultsStore::trialFingerprints). Used by tests that run an experiment in pieces elsewhere
// (shell scripts, Slurm jobs) and check the pieces add up to a one-process run.
//   compare_results A.db B.db    exit 0 when equal, 1 (and the first differences) when not
//   compare_results --trials A.db  prints the number of trials A.db holds
// Exit 2 when a file cannot be read as a results database.
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "pretouch/experiment/results_store.hpp"

using pretouch::ResultsStore;

namespace {

std::size_t countTrials(const std::vector<std::string>& lines) {
  return static_cast<std::size_t>(std::count_if(
      lines.begin(), lines.end(), [](const auto& l) { return l.rfind("trial|", 0) == 0; }));
}

/// The lines of `a` missing from `b`, at most `limit` of them (both are sorted by key).
std::vector<std::string> missing(const std::vector<std::string>& a,
                                 const std::vector<std::string>& b, std::size_t limit) {
  std::vector<std::string> sa(a), sb(b), out;
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  std::set_difference(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(out));
  if (out.size() > limit) out.resize(limit);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.size() == 2 && args[0] == "--trials") {
      std::cout << ResultsStore(args[1], false).finishedTrials().size() << "\n";
      return 0;
    }
    if (args.size() != 2 || args[0].rfind("-", 0) == 0) {
      std::cerr << "usage: compare_results A.db B.db | compare_results --trials A.db\n";
      return 2;
    }
    const auto a = ResultsStore(args[0], false).trialFingerprints();
    const auto b = ResultsStore(args[1], false).trialFingerprints();
    if (a == b) {
      std::cout << "equal: " << countTrials(a) << " trials, " << a.size()
                << " trial, iteration and probe rows\n";
      return 0;
    }
    std::cout << "different: " << args[0] << " has " << countTrials(a) << " trials (" << a.size()
              << " rows), " << args[1] << " " << countTrials(b) << " (" << b.size() << " rows)\n";
    for (const auto& l : missing(a, b, 10))
      std::cout << "  only in " << args[0] << ": " << l << "\n";
    for (const auto& l : missing(b, a, 10))
      std::cout << "  only in " << args[1] << ": " << l << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "compare_results: " << e.what() << "\n";
    return 2;
  }
}
