// `pretouch plan`: what the loop's first iteration would do on one frame, without moving.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <unordered_map>

#include "commands.hpp"
#include "frame_input.hpp"
#include "pretouch/core/clock.hpp"
#include "pretouch/engine/probe_planner.hpp"
#include "pretouch/engine/trial.hpp"
#include "pretouch/engine/trial_record.hpp"

namespace fs = std::filesystem;

namespace pretouch::cli {
namespace {

struct Options {
  FrameInput in;
  std::string record;
  int top = 0;  ///< Candidates weighed; 0: loop.max_candidates.
  bool per_object = false;
  bool judge = false;  ///< With --scene: execute each weighed candidate in the simulated world.
  std::string seed;    ///< Trial seed for --scene; empty: the config's.
};

/// Which segmented object a world point belongs to: the object whose returns lie nearest in the
/// table plane (the priors extend an object behind and below what the camera saw, never onto
/// its neighbour). A 1 cm grid of the objects' returns, searched ring by ring.
class ObjectLabels {
 public:
  ObjectLabels(const DepthFrame& frame, const TabletopSegmentation& seg) {
    for (std::size_t k = 0; k < seg.object_pixels.size(); ++k) {
      Vec3 sum = Vec3::Zero();
      for (int i : seg.object_pixels[k]) {
        const Vec3 w =
            frame.world_T_camera * frame.points_camera[static_cast<std::size_t>(i)].cast<double>();
        sum += w;
        grid_.emplace(key(cellOf(w.x()), cellOf(w.y())), static_cast<int>(k));
      }
      centroids_.push_back(sum / std::max<std::size_t>(1, seg.object_pixels[k].size()));
    }
  }
  std::size_t size() const { return centroids_.size(); }
  const Vec3& centroid(std::size_t k) const { return centroids_[k]; }
  /// The object index, or -1 when no object's return lies within kMaxRings cm.
  int of(const Vec3& w) const {
    const long cx = cellOf(w.x()), cy = cellOf(w.y());
    for (long r = 0; r <= kMaxRings; ++r) {
      int best = -1;
      double best_d = 1e18;
      for (long dx = -r; dx <= r; ++dx)
        for (long dy = -r; dy <= r; ++dy) {
          if (std::max(std::labs(dx), std::labs(dy)) != r) continue;
          auto range = grid_.equal_range(key(cx + dx, cy + dy));
          for (auto it = range.first; it != range.second; ++it) {
            const double d = double(dx * dx + dy * dy);
            if (d < best_d) best_d = d, best = it->second;
          }
        }
      if (best >= 0) return best;
    }
    return -1;
  }

 private:
  static constexpr double kCellM = 0.01;
  static constexpr long kMaxRings = 15;
  static long cellOf(double v) { return static_cast<long>(std::floor(v / kCellM)); }
  static long long key(long x, long y) {
    return (static_cast<long long>(x) << 32) ^ (y & 0xffffffffLL);
  }
  std::unordered_multimap<long long, int> grid_;
  std::vector<Vec3> centroids_;
};

std::string mm(const Vec3& x) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.0f, %.0f, %.0f) mm", 1e3 * x.x(), 1e3 * x.y(), 1e3 * x.z());
  return buf;
}

/// What the loop would do with one candidate.
struct Weighed {
  GraspCandidate g;
  int object = -1;
  bool reachable = true;
  std::string blocked;
  StabilityResult st;
  bool weighed = false;
  std::vector<ProbeRecord> probes;  ///< The weak contacts' probes, planned or refused (skipped).
  int runnable = 0;
  std::string verdict;
  std::string judged;  ///< --judge: the simulator's verdict on executing it.
};

int run(const Options& o) {
  FramePipeline pipe = loadFramePipeline(o.in);
  const Config& c = pipe.config;
  Engine engine(c, *pipe.registry);
  if (!engine.planner) throw Error(pipe.config_path + ": names no grasp planner; plan needs one");
  if (!engine.stability)
    throw Error(pipe.config_path + ": names no stability metric; plan needs one");

  // A trial integrates loop.depth_frames frames before the priors; a recorded frame stands for
  // that many identical ones, so s_left/s_right mean what they mean in a trial.
  // A scene is captured as a trial with the same seed captures it (the same frames, the same
  // first iteration).
  std::uint64_t seed = c.seed;
  if (!o.seed.empty() && !parseSeed(o.seed, &seed))
    throw ConfigError({{SourceMark{}, "--seed",
                        o.seed + ": expected a whole number from 1 to 9000000000000000"}});
  Perceived p = perceiveFrame(engine, o.in, c.loop.depth_frames, seed, hardwareSeedFor(seed));
  printPerceived(p, engine, !o.in.scene.empty());

  const ObjectLabels objects(p.frame, p.seg);
  for (std::size_t k = 0; k < objects.size(); ++k)
    std::printf("object %zu:         centre %s, %zu pixels\n", k + 1,
                mm(objects.centroid(k)).c_str(), p.seg.object_pixels[k].size());

  auto t = SteadyClock::now();
  const ProbabilisticCloud cloud = objectCloud(p.map, p.seg.table, c.workspace, &p.sensed);
  GraspCandidates cands;
  if (o.per_object && objects.size() > 1) {
    std::vector<ProbabilisticCloud> parts(objects.size());
    for (auto& part : parts) part.resolution_m = cloud.resolution_m;
    for (const auto& q : cloud.points)
      if (const int k = objects.of(q.position_m); k >= 0)
        parts[static_cast<std::size_t>(k)].points.push_back(q);
    for (const auto& part : parts) {
      if (part.empty()) continue;
      const GraspCandidates got = engine.planner.call(
          [&](GraspPlanner& pl) { return pl.plan(part, c.gripper, p.seg.table); });
      cands.insert(cands.end(), got.begin(), got.end());
    }
    std::stable_sort(
        cands.begin(), cands.end(),
        [](const GraspCandidate& a, const GraspCandidate& b) { return a.score > b.score; });
  } else {
    cands = engine.planner.call(
        [&](GraspPlanner& pl) { return pl.plan(cloud, c.gripper, p.seg.table); });
  }
  const double plan_s = secondsSince(t);
  if (engine.motion)
    engine.motion.call([&](MotionChecker& m) {
      m.setEnvironment(p.map, p.seg.table, c.gripper);
      return 0;
    });

  const std::size_t top =
      std::min(cands.size(), static_cast<std::size_t>(o.top > 0 ? o.top : c.loop.max_candidates));
  const ProbePlanner probes(c.loop, c.gripper, p.map.resolution(), p.seg.table.normal);
  auto weak = [&](double s) { return s < c.loop.stability_threshold - 1e-6; };
  if (o.judge)
    // The same trial seed sets the world up as it was captured.
    engine.hardware.call([&](Hardware& h) {
      if (h.activate() != HardwareStatus::ok || h.beginTrial(seed) != HardwareStatus::ok)
        throw PluginError(engine.hardware.name(), "--judge: " + h.lastError());
      return 0;
    });
  std::vector<Weighed> rows;
  int chosen = -1;
  int judged_total = 0, judged_success = 0;
  for (std::size_t k = 0; k < top; ++k) {
    Weighed w;
    w.g = cands[k];
    w.object = objects.of(0.5 * (w.g.contacts_world[0] + w.g.contacts_world[1]));
    // The loop's home: above the pregrasp, where every approach starts.
    Pose home = w.g.world_T_pregrasp;
    home.translation() += Vec3(0, 0, 0.15);
    if (engine.motion) {
      w.blocked = engine.motion.call([&](MotionChecker& m) {
        const MotionPlan mp = m.planPath(home, w.g.world_T_pregrasp, w.g.opening_m);
        if (!mp.found) return "no free path to the pregrasp: " + mp.reason;
        std::string seg;
        if (!m.segmentFree(w.g.world_T_pregrasp, w.g.world_T_tool, w.g.opening_m, &seg))
          return "approach blocked: " + seg;
        return std::string();
      });
      w.reachable = w.blocked.empty();
    }
    w.st = engine.stability.call(
        [&](StabilityMetric& m) { return m.evaluate(w.g, c.gripper, cloud); });
    w.weighed = true;
    if (!w.reachable) {
      w.verdict = "unreachable: " + w.blocked;
    } else if (!weak(w.st[Finger::left].s) && !weak(w.st[Finger::right].s)) {
      w.verdict = "stable: would grasp";
    } else if (!engine.pretouch_sensor) {
      w.verdict = c.loop.best_effort_grasp ? "weak, no pretouch sensor: best-effort grasp"
                                           : "weak, no pretouch sensor: no stable grasp";
    } else {
      std::vector<Finger> order{Finger::left, Finger::right};
      if (w.st[Finger::right].s < w.st[Finger::left].s) std::swap(order[0], order[1]);
      std::string what;
      for (Finger f : order) {
        if (!weak(w.st[f].s)) continue;
        ProbePlan plan = probes.aim(w.g, f, w.st[f], cloud);
        if (plan.ok && engine.motion)
          plan = engine.motion.call(
              [&](MotionChecker& m) { return probes.clear(plan, m, home, cloud); });
        ProbeRecord rec;
        rec.finger = f;
        rec.motion = plan.motion;
        rec.skipped = plan.ok ? "planned, not run (pretouch plan)" : plan.why_not;
        if (plan.ok) {
          ++w.runnable;
          rec.why = "s_" + std::string(toString(f)) + " below s_t";
        }
        w.probes.push_back(rec);
        what += std::string(what.empty() ? "" : "; ") + toString(f) +
                (plan.ok ? " toward " + mm(plan.motion.target_m)
                         : " cannot be probed: " + plan.why_not);
      }
      w.verdict = (w.runnable > 0 ? "would probe " : "weak, unprobeable: ") + what;
    }
    if (o.judge) {
      // The sim judges a grasp without changing its world: each candidate sees the same scene.
      const GraspOutcome out =
          engine.hardware.call([&](Hardware& h) { return h.executeGrasp(w.g); });
      w.judged = (out.success     ? "success"
                  : out.disturbed ? "disturbed: "
                                  : "fails: ") +
                 (out.success ? std::string() : out.reason);
      ++judged_total;
      if (out.success) ++judged_success;
    }
    const bool takes =
        w.reachable && (w.verdict.rfind("stable", 0) == 0 ||
                        w.verdict.rfind("weak, no pretouch", 0) == 0 || w.runnable > 0);
    if (chosen < 0 && takes) chosen = static_cast<int>(k);
    rows.push_back(w);
  }

  std::printf("candidates:       %zu from %s%s in %.1f ms on %zu cells (mass %.0f); s_t %.2f\n",
              cands.size(), engine.planner.name().c_str(),
              o.per_object && objects.size() > 1 ? " (each object on its own)" : "", 1e3 * plan_s,
              cloud.size(), cloud.mass(), c.loop.stability_threshold);
  std::printf("%4s %-7s %-16s %8s %7s %7s  %s\n", "rank", "object", "family", "score", "s_left",
              "s_right", "what the loop would do");
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Weighed& w = rows[k];
    const std::string obj = w.object >= 0 ? std::to_string(w.object + 1) : "-";
    std::printf("%s%3zu %-7s %-16s %8.3f %7.2f %7.2f  %s\n",
                static_cast<int>(k) == chosen ? "*" : " ", k + 1, obj.c_str(), w.g.family.c_str(),
                w.g.score, w.st[Finger::left].s, w.st[Finger::right].s, w.verdict.c_str());
    if (o.judge) std::printf("%31s sim judge: %s\n", "", w.judged.c_str());
  }
  if (o.judge) {
    std::string taken;
    if (chosen >= 0)
      taken = rows[static_cast<std::size_t>(chosen)].judged.rfind("success", 0) == 0
                  ? ", the one taken would"
                  : ", the one taken would not";
    std::printf("sim judge:        %d of %d candidates weighed would grasp the object%s\n",
                judged_success, judged_total, taken.c_str());
  }
  std::string summary;
  if (chosen >= 0)
    summary = "the first iteration takes candidate #" + std::to_string(chosen + 1) + ": " +
              rows[static_cast<std::size_t>(chosen)].verdict;
  else if (cands.empty())
    summary = "the planner found no candidate";
  else
    summary =
        "no candidate of the first " + std::to_string(rows.size()) + " can be grasped or probed";
  std::printf("%s\n", summary.c_str());

  if (!o.record.empty()) {
    TrialResult r;
    r.seed = seed;
    // There is no outcome for "planned only"; the reason says that nothing was executed.
    r.outcome = TrialOutcome::no_stable_grasp;
    r.reason = "plan only, nothing executed: " + summary;
    r.frame_returns = p.frame.validCount();
    r.cells_after_depth = p.occupied_after_depth;
    r.cells_after_priors = p.occupied_after_priors;
    r.setup_times.capture_s = 1e-3 * p.ms_capture;
    r.setup_times.integrate_s = 1e-3 * p.ms_integrate;
    r.setup_times.segment_s = 1e-3 * p.ms_segment;
    for (const auto& [name, ms] : p.prior_ms) r.setup_times.priors_s += 1e-3 * ms;
    IterationRecord it;
    it.index = 1;
    it.cloud_points = cloud.size();
    it.cloud_mass = cloud.mass();
    it.candidates = cands.size();
    it.ranking.assign(cands.begin(), cands.begin() + static_cast<std::ptrdiff_t>(top));
    it.times.plan_s = plan_s;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const Weighed& w = rows[k];
      if (static_cast<int>(k) == chosen) {
        it.has_candidate = true;
        it.candidate = w.g;
        it.stability = w.st;
        it.probes = w.probes;
        break;
      }
      it.rejected.push_back("#" + std::to_string(k + 1) + " " + w.g.family + ": " + w.verdict);
    }
    r.iterations.push_back(it);
    // The files a trial's record holds for its first iteration, named as runTrial names them.
    const std::string base = (fs::path(o.record) / "iter_01").string();
    p.map.save(base + "_map.bt");
    p.map.save(base + "_map.ot");
    savePcd(cloud, base + "_cloud.pcd");
    writeTrialJson(r, (fs::path(o.record) / "trial.json").string());
    plotTrialDir(o.record);
    std::printf("recorded to %s/ (trial.json, iter_01_map.bt/.ot, iter_01_cloud.pcd, trial.svg)\n",
                o.record.c_str());
  }
  return kExitOk;
}

}  // namespace

void addPlanCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "plan",
      "Perceive one frame, then plan and weigh the grasp candidates as the loop's first "
      "iteration would: ranked candidates with s_left/s_right and the contacts it would probe "
      "(nothing moves)");
  auto o = std::make_shared<Options>();
  o->in.add(*cmd);
  cmd->add_option("--top", o->top, "Candidates to weigh (default: loop.max_candidates)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "With --scene: the trial seed (default: the config's seed)");
  cmd->add_flag("--per-object", o->per_object,
                "Plan on each segmented object's cells on its own (default: the whole cloud, as a "
                "trial does)");
  cmd->add_flag("--judge", o->judge,
                "With --scene: also execute each weighed candidate in the simulated world and "
                "print the simulator's verdict (the world is not changed by it)");
  cmd->add_option("--record", o->record,
                  "Write trial.json, the map and cloud of iteration 1 and trial.svg here");
  cmd->callback([o, &exit_code] {
    if (const std::string why = o->in.missing(); !why.empty())
      throw CLI::ValidationError("plan", why);
    if (o->judge && o->in.scene.empty())
      throw CLI::ValidationError("plan",
                                 "--judge needs --scene: only the simulated world can "
                                 "judge a grasp without executing it");
    if (!o->record.empty()) {
      if (const std::string why = checkWritableDir(o->record); !why.empty()) {
        std::cerr << "pretouch plan: --record '" << o->record << "': " << why << "\n";
        exit_code = kExitBadConfig;
        return;
      }
    }
    exit_code = exitCodeOf("plan", [&] { return run(*o); });
  });
}

}  // namespace pretouch::cli
