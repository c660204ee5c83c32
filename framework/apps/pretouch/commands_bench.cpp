// `pretouch bench EXPERIMENT`: every trial of an experiment in worker processes, into SQLite,
// then a summary table. `pretouch bench merge` joins shards.
//
// Each trial runs in a process forked from this one after every config was validated: a plugin
// that crashes or hangs ends its own trial (outcome fault, with the signal or "timed out") and
// nothing else. The worker sends its trial record as JSON over a pipe; only this process writes
// the database, one transaction per trial, so an interrupted run keeps every finished trial.
#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "pretouch/core/clock.hpp"
#include "pretouch/core/interrupt.hpp"
#include "pretouch/core/parallel.hpp"
#include "pretouch/engine/trial_record.hpp"
#include "pretouch/experiment/results_store.hpp"

namespace fs = std::filesystem;

namespace pretouch::cli {
namespace {

using Clock = SteadyClock;

struct BenchOptions {
  std::string experiment, out, summary_json, record_failures, shard;
  int trials = 0, jobs = 0;
  std::uint64_t seed = 0;
  bool resume = false, force = false;
  double timeout_margin_s = 60.0;
};

std::string commandLine() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::replace(all.begin(), all.end(), '\0', ' ');
  while (!all.empty() && all.back() == ' ') all.pop_back();
  return all;
}

std::string gitDescribe() {
  const std::string cmd = std::string("git -C '") + PRETOUCH_SOURCE_DIR +
                          "' describe --always --dirty --tags 2>/dev/null";
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[128];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out.empty() ? "unknown" : out;
}

std::string isoNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string hostName() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

std::string duration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// Done/total, trials per second and an ETA: a bar redrawn in place on a terminal, a line per
/// tenth of the run otherwise (logs, CI).
class Progress {
 public:
  Progress(int total, bool tty) : total_(total), tty_(tty), t0_(Clock::now()) {}
  void update(int done, int faults) {
    const double el = secondsSince(t0_);
    const double rate = el > 0 ? done / el : 0.0;
    const double eta = rate > 0 ? (total_ - done) / rate : -1;
    char line[160];
    if (tty_) {
      const int width = 30, fill = total_ ? width * done / total_ : width;
      std::string bar(static_cast<std::size_t>(fill), '=');
      bar.resize(width, ' ');
      std::snprintf(line, sizeof line, "\r[%s] %d/%d  %.1f trials/s  ETA %s%s", bar.c_str(), done,
                    total_, rate, duration(eta).c_str(),
                    faults ? ("  " + std::to_string(faults) + " fault(s)").c_str() : "");
      std::cerr << line << std::flush;
      if (done == total_) std::cerr << "\n";
      return;
    }
    const int tenth = total_ ? 10 * done / total_ : 10;
    if (tenth <= last_tenth_ && done != total_) return;
    last_tenth_ = tenth;
    std::snprintf(line, sizeof line, "bench: %d/%d trials (%d %%), %.1f trials/s, ETA %s%s", done,
                  total_, total_ ? 100 * done / total_ : 100, rate, duration(eta).c_str(),
                  faults ? (", " + std::to_string(faults) + " fault(s)").c_str() : "");
    std::cerr << line << "\n";
  }

 private:
  int total_;
  bool tty_;
  Clock::time_point t0_;
  int last_tenth_ = 0;
};

/// A trial the worker could not report itself: died, timed out, or sent garbage.
TrialResult faultResult(std::uint64_t seed, const std::string& why) {
  TrialResult r;
  r.seed = seed;
  r.outcome = TrialOutcome::fault;
  r.reason = why;
  return r;
}

std::string recordDirFor(const BenchOptions& o, const std::string& variant,
                         const std::string& scene, const TrialKey& k) {
  return (fs::path(o.record_failures) / variant / scene /
          ("trial_" + std::to_string(k.index) + "_seed_" + std::to_string(k.seed)))
      .string();
}

/// A trial touches tens of megabytes of fresh memory (a camera frame, the map, clouds), and each
/// 4 KiB page's first touch is a fault, microseconds apiece on a virtual machine: about a tenth
/// of a trial. So the worker keeps its allocations in the heap (glibc would map and unmap each
/// buffer of megabytes anew), grows the heap in large steps, and asks for transparent huge pages
/// on it (the kernel's "madvise" mode, Debian's default): a 2 MiB page is one fault.
void preferHugePages() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // the most glibc takes (64-bit)
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
  // More than the free space the parent left in its heap: the heap grows now, by the pad too,
  // and the advice below covers what the trial will use (growth past it gets small pages).
  void* block = malloc(31 << 20);
  if (block) static_cast<volatile char*>(block)[0] = 0;  // used, so it is not optimised away
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    unsigned long lo = 0, hi = 0;
    if (line.find("[heap]") != std::string::npos &&
        std::sscanf(line.c_str(), "%lx-%lx", &lo, &hi) == 2 && hi > lo)
      madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // a hint: failure is fine
  }
  free(block);
}

/// The worker: runs one trial and writes its record to `fd`. Never returns.
[[noreturn]] void runWorker(int fd, const Config& config, const PluginRegistry& registry,
                            const TrialKey& key, const std::string& record_dir, int threads) {
  // The workers share the machine's cores: a worker's own parallel loops (camera, priors,
  // segmentation) get its share, or they compete with the other workers' trials.
  setThreadBudget(threads);
  preferHugePages();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  // Plugins may print; the parent's terminal belongs to the progress bar.
  const int null = open("/dev/null", O_WRONLY);
  if (null >= 0) dup2(null, STDOUT_FILENO), dup2(null, STDERR_FILENO);
  TrialResult r;
  std::ofstream log;
  try {
    TrialOptions opts;
    opts.seed = key.seed;
    if (!record_dir.empty()) {
      fs::create_directories(record_dir);
      opts.record_dir = record_dir;
      log.open(fs::path(record_dir) / "run.log");
      opts.log = [&log](const std::string& line) { log << line << "\n"; };
    }
    Engine engine(config, registry);
    r = runTrial(engine, opts);
  } catch (const std::exception& e) {
    r = faultResult(key.seed, e.what());
  }
  if (!record_dir.empty()) {
    log.close();
    std::error_code ec;
    if (r.outcome == TrialOutcome::grasped) {
      fs::remove_all(record_dir, ec);
    } else {
      try {
        plotTrialDir(record_dir);
      } catch (const std::exception&) {  // a fault before the first iteration has nothing to draw
      }
    }
  }
  const std::string text = trialToJson(r, -1);
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = write(fd, text.data() + off, text.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) _exit(3);
    off += static_cast<std::size_t>(n);
  }
  close(fd);
  _exit(0);
}

struct Worker {
  pid_t pid = -1;
  int fd = -1;
  TrialKey key;
  std::string buffer;
  Clock::time_point start, deadline;
  bool timed_out = false;
};

std::string signalText(int sig) {
  const char* name = strsignal(sig);
  return "the trial's process was killed by signal " + std::to_string(sig) + " (" +
         (name ? name : "?") + ")";
}

void printSummary(const Experiment& e, const std::vector<SummaryRow>& rows, double wall_s,
                  int trials_run) {
  std::printf("\n%s (seed %llu): %d trials run in %s", e.name.c_str(),
              static_cast<unsigned long long>(e.seed), trials_run, duration(wall_s).c_str());
  if (wall_s > 0 && trials_run > 0) std::printf(", %.1f trials/s", trials_run / wall_s);
  std::printf("\n\n%-14s %-16s %6s %7s %6s %-14s %7s %7s %5s  %s\n", "scene", "variant", "trials",
              "grasped", "rate", "95% CI", "probes", "p/grasp", "dist", "outcomes");
  std::string last_scene;
  for (const auto& r : rows) {
    std::string outcomes;
    for (const auto& [k, n] : r.outcomes)
      outcomes += (outcomes.empty() ? "" : ", ") + k + " " + std::to_string(n);
    char ci[32];
    std::snprintf(ci, sizeof ci, "[%.2f, %.2f]", r.ci95_low, r.ci95_high);
    std::printf("%-14s %-16s %6d %7d %6.2f %-14s %7.2f %7.2f %5d  %s\n",
                r.scene == last_scene ? "" : r.scene.c_str(), r.variant.c_str(), r.trials,
                r.successes, r.success_rate, ci, r.mean_probes, r.mean_probes_per_grasp,
                r.disturbed, outcomes.c_str());
    const bool next_same = &r != &rows.back() && (&r + 1)->scene == r.scene;
    if (r.reference.trials > 0 && !next_same) {
      double lo, hi;
      wilsonInterval(r.reference.successes, r.reference.trials, &lo, &hi);
      std::snprintf(ci, sizeof ci, "[%.2f, %.2f]", lo, hi);
      char ppg[16] = "-";
      if (r.reference.probes_per_grasp >= 0)
        std::snprintf(ppg, sizeof ppg, "%.2f", r.reference.probes_per_grasp);
      std::printf("%-14s %-16s %6d %7d %6.2f %-14s %7s %7s %5s  %s\n", "", "(published)",
                  r.reference.trials, r.reference.successes,
                  static_cast<double>(r.reference.successes) / r.reference.trials, ci, "-", ppg,
                  "-", r.reference.source.c_str());
    }
    last_scene = r.scene;
  }
  std::printf(
      "\nrate: grasped / trials; 95%% CI: Wilson score interval; probes: mean per trial; "
      "p/grasp: mean probes of the trials that grasped; dist: trials in which the object was "
      "touched before the grasp\n");
}

void writeSummaryJson(const std::string& path, const std::vector<SummaryRow>& rows) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json row{{"variant", r.variant},
                       {"scene", r.scene},
                       {"trials", r.trials},
                       {"successes", r.successes},
                       {"success_rate", r.success_rate},
                       {"ci95", {r.ci95_low, r.ci95_high}},
                       {"mean_probes", r.mean_probes},
                       {"mean_probes_per_grasp", r.mean_probes_per_grasp},
                       {"disturbed", r.disturbed},
                       {"mean_iterations", r.mean_iterations},
                       {"outcomes", r.outcomes},
                       {"trials_per_s", r.trials_per_s}};
    if (r.reference.trials > 0)
      row["reference"] = {{"source", r.reference.source},
                          {"trials", r.reference.trials},
                          {"successes", r.reference.successes},
                          {"probes_per_grasp", r.reference.probes_per_grasp}};
    j.push_back(row);
  }
  std::ofstream f(path);
  if (!f) throw Error(path + ": cannot write the summary");
  f << j.dump(2) << "\n";
}

/// Parses "I/N" (1 <= I <= N).
bool parseShard(const std::string& s, int* shard, int* shards) {
  if (s.empty()) return *shard = 1, *shards = 1, true;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%d/%d%c", shard, shards, &extra) != 2) return false;
  return *shards >= 1 && *shard >= 1 && *shard <= *shards;
}

int runBench(const BenchOptions& o, const PluginPolicy& policy) {
  int shard = 1, shards = 1;
  if (!parseShard(o.shard, &shard, &shards)) {
    std::cerr << "pretouch bench: --shard " << o.shard
              << ": expected I/N with 1 <= I <= N (e.g. 2/4: the second of four shards)\n";
    return kExitBadConfig;
  }
  Experiment e;
  std::vector<VariantSetup> setups;
  try {
    e = loadExperiment(o.experiment, o.trials);
    if (o.seed) e.seed = o.seed;
    setups = prepareExperiment(e, policy);
  } catch (const ConfigError& err) {
    printDiagnostics(err);
    return kExitBadConfig;
  }
  const std::string out = o.out.empty() ? "out/bench/" + e.name + ".db" : o.out;
  std::unique_ptr<ResultsStore> store;
  try {
    std::error_code ec;
    if (fs::exists(out, ec) && !o.resume) {
      if (!o.force) {
        std::cerr << "pretouch bench: " << out
                  << ": exists; pass --resume to run only its missing trials, --force to start "
                     "it anew, or choose another --out\n";
        return kExitBadConfig;
      }
      // --force: only a results file of ours is replaced.
      { ResultsStore check(out, false); }
      for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(out + suffix, ec);
    }
    if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path(), ec);
    store = std::make_unique<ResultsStore>(out, true);
    store->bindExperiment(e);
  } catch (const Error& err) {
    std::cerr << "pretouch bench: " << err.what() << "\n";
    return kExitBadConfig;
  }

  std::vector<TrialKey> keys = shardTrials(experimentTrials(e), shard, shards);
  const auto finished = store->finishedTrials();
  const std::set<std::string> done(finished.begin(), finished.end());
  std::vector<TrialKey> todo;
  for (const auto& k : keys)
    if (!done.count(
            ResultsStore::trialKey(e.variants[k.variant].name, e.scenes[k.scene].name, k.index)))
      todo.push_back(k);
  const int jobs = o.jobs > 0 ? o.jobs : std::max(1u, std::thread::hardware_concurrency());
  const int worker_threads = std::max(1, threadBudget() / jobs);
  std::cerr << "bench: " << e.name << ": " << e.variants.size() << " variant(s) x "
            << e.scenes.size() << " scene(s), " << keys.size() << " trials"
            << (shards > 1 ? " in shard " + o.shard : "") << "; " << todo.size() << " to run on "
            << jobs << " worker(s) of " << worker_threads << " thread(s), into " << out << "\n";

  RunInfo info;
  info.command_line = commandLine();
  info.started_at = isoNow();
  info.git_describe = gitDescribe();
  info.host = hostName();
  info.framework_version = PRETOUCH_FRAMEWORK_VERSION;
  info.shard = o.shard.empty() ? "1/1" : o.shard;
  info.jobs = jobs;
  const std::int64_t run = store->beginRun(info);

  // A second Ctrl-C ends this process at once; SQLite keeps every trial committed before it.
  const InterruptScope interrupts;
  std::signal(SIGPIPE, SIG_IGN);
  Progress progress(static_cast<int>(todo.size()), isatty(STDERR_FILENO));
  const auto t0 = Clock::now();
  std::map<pid_t, Worker> running;
  std::size_t next = 0;
  int stored = 0, faults = 0;
  // Interrupted (Ctrl-C, or SIGTERM as Slurm sends on scancel and at a time limit): no new
  // trials; the loop ends once the running ones are killed and reaped.
  while ((!interruptRequested() && next < todo.size()) || !running.empty()) {
    while (!interruptRequested() && next < todo.size() && static_cast<int>(running.size()) < jobs) {
      const TrialKey k = todo[next++];
      const Config& cfg = setups[k.variant].per_scene[k.scene];
      const std::string rec =
          o.record_failures.empty()
              ? ""
              : recordDirFor(o, e.variants[k.variant].name, e.scenes[k.scene].name, k);
      int fds[2];
      if (pipe2(fds, O_CLOEXEC) != 0) throw Error("bench: cannot create a pipe");
      std::cout.flush(), std::cerr.flush();
      const pid_t pid = fork();
      if (pid < 0) throw Error("bench: fork failed");
      if (pid == 0) {
        close(fds[0]);
        runWorker(fds[1], cfg, *setups[k.variant].registry, k, rec, worker_threads);
      }
      close(fds[1]);
      Worker w;
      w.pid = pid, w.fd = fds[0], w.key = k, w.start = Clock::now();
      w.deadline =
          w.start + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(cfg.loop.time_budget_s + o.timeout_margin_s));
      running[pid] = std::move(w);
    }
    if (interruptRequested())
      for (auto& [pid, w] : running) kill(pid, SIGKILL);
    // Read what the workers sent; a closed pipe means the worker is done (or dead).
    std::vector<pollfd> pfds;
    for (auto& [pid, w] : running)
      if (w.fd >= 0) pfds.push_back({w.fd, POLLIN, 0});
    if (!pfds.empty()) poll(pfds.data(), pfds.size(), 100);
    for (auto& [pid, w] : running) {
      if (w.fd < 0) continue;
      for (const auto& p : pfds)
        if (p.fd == w.fd && (p.revents & (POLLIN | POLLHUP | POLLERR))) {
          char buf[65536];
          const ssize_t n = read(w.fd, buf, sizeof buf);
          if (n > 0)
            w.buffer.append(buf, static_cast<std::size_t>(n));
          else if (n == 0 || errno != EINTR)
            close(w.fd), w.fd = -1;
        }
      if (w.fd >= 0 && Clock::now() > w.deadline && !w.timed_out) {
        w.timed_out = true;
        kill(w.pid, SIGKILL);
      }
    }
    // Reap the workers whose pipe closed.
    for (auto it = running.begin(); it != running.end();) {
      Worker& w = it->second;
      if (w.fd >= 0) {
        ++it;
        continue;
      }
      int status = 0;
      if (waitpid(w.pid, &status, 0) < 0) status = 0;
      const double wall_s = secondsSince(w.start);
      TrialRow row;
      row.variant = e.variants[w.key.variant].name;
      row.scene = e.scenes[w.key.scene].name;
      row.index = w.key.index;
      row.wall_s = wall_s;
      bool keep = true;
      if (w.timed_out) {
        row.result = faultResult(w.key.seed,
                                 "timed out: the trial ran past loop.time_budget_s + " +
                                     std::to_string(static_cast<int>(o.timeout_margin_s)) + " s");
      } else if (WIFSIGNALED(status)) {
        // Interrupted, not crashed: not a result, --resume runs it again. SIGKILL is ours once
        // interrupted; SIGINT and SIGTERM come from outside to the whole process group (Ctrl-C,
        // Slurm's scancel or time limit), and may reach the worker before this process has seen
        // its own.
        const int sig = WTERMSIG(status);
        keep = !(sig == SIGINT || sig == SIGTERM || (interruptRequested() && sig == SIGKILL));
        row.result = faultResult(w.key.seed, signalText(WTERMSIG(status)));
      } else {
        try {
          row.result = trialFromJson(w.buffer, "worker of trial " + std::to_string(w.key.index));
        } catch (const Error& err) {
          row.result =
              faultResult(w.key.seed, std::string("the trial's process exited with status ") +
                                          std::to_string(WEXITSTATUS(status)) +
                                          " without a record: " + err.what());
        }
      }
      if (keep) {
        if (row.result.outcome == TrialOutcome::fault) ++faults;
        store->addTrial(run, row);
        ++stored;
        progress.update(stored, faults);
      }
      it = running.erase(it);
    }
  }
  const double wall_s = secondsSince(t0);
  store->endRun(run, wall_s, stored);
  const auto rows = store->summary(&e);
  printSummary(e, rows, wall_s, stored);
  if (!o.summary_json.empty()) writeSummaryJson(o.summary_json, rows);
  std::cout << "results: " << out;
  if (!o.summary_json.empty()) std::cout << ", summary: " << o.summary_json;
  if (!o.record_failures.empty())
    std::cout << ", failed trials recorded under " << o.record_failures;
  std::cout << "\n";
  if (interruptRequested()) {
    std::cerr << "bench: interrupted; " << stored << " of " << todo.size()
              << " trials stored; run again with --resume to finish\n";
    return 130;
  }
  return kExitOk;
}

}  // namespace

void addBenchCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "bench", "Run an experiment (variants x scenes x trials) in worker processes into SQLite");
  auto o = std::make_shared<BenchOptions>();
  auto plugins = std::make_shared<PluginOptions>();
  plugins->add(*cmd);
  cmd->add_option("experiment", o->experiment,
                  "Experiment file (configs/experiments/*.yaml; see docs/experiments.md)");
  cmd->add_option("--trials", o->trials, "Trials per (variant, scene), instead of the file's")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o->seed,
                  "Seed of trial 0 (trial k uses seed + k), instead of the file's")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", o->jobs, "Trials at a time (default: the number of cores)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "Results database (default out/bench/NAME.db)");
  cmd->add_option("--summary-json", o->summary_json,
                  "Also write the summary here as a list of records");
  cmd->add_option("--record-failures", o->record_failures,
                  "Keep the record and picture of every trial that did not end grasped here");
  cmd->add_option("--shard", o->shard, "Run only shard I of N (I/N) of the trials");
  cmd->add_flag("--resume", o->resume, "Run only the trials missing from --out");
  cmd->add_flag("--force", o->force, "Replace an existing results file of the same name");
  cmd->add_option("--timeout-margin-s", o->timeout_margin_s,
                  "A trial running this long past loop.time_budget_s is killed (fault)")
      ->check(CLI::NonNegativeNumber);

  auto* merge = cmd->add_subcommand("merge", "Join shards of one experiment into one database");
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto merged = std::make_shared<std::string>();
  merge->add_option("shards", *inputs, "Shard databases")->required();
  merge->add_option("-o,--out", *merged, "The merged database (must not exist)")->required();
  merge->callback([inputs, merged, &exit_code] {
    try {
      ResultsStore::merge(*inputs, *merged);
      ResultsStore m(*merged, false);
      int n = 0;
      for (const auto& r : m.summary()) n += r.trials;
      std::cout << "merged " << inputs->size() << " shard(s), " << n << " trials, into " << *merged
                << "\n";
      exit_code = kExitOk;
    } catch (const Error& e) {
      std::cerr << "pretouch bench merge: " << e.what() << "\n";
      exit_code = kExitBadConfig;
    }
  });

  cmd->callback([o, plugins, merge, cmd, &exit_code] {
    if (merge->parsed()) return;
    if (o->experiment.empty()) {
      std::cerr
          << "pretouch bench: name an experiment file (e.g. configs/experiments/table1.yaml)\n"
          << cmd->help();
      exit_code = kExitBadConfig;
      return;
    }
    try {
      exit_code = runBench(*o, plugins->policy());
    } catch (const Error& e) {
      std::cerr << "pretouch bench: " << e.what() << "\n";
      exit_code = kExitFailure;
    }
  });
}

}  // namespace pretouch::cli
