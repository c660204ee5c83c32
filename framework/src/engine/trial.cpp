#include "pretouch/engine/trial.hpp"
#include "pretouch/core/clock.hpp"
#include "pretouch/core/interrupt.hpp"
#include "pretouch/engine/probe_planner.hpp"
#include "pretouch/engine/trial_record.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "pretouch/perception/tabletop.hpp"

namespace fs = std::filesystem;

namespace pretouch {
namespace {

using Clock = SteadyClock;

// Seeds for the parts of one trial, derived so that each stream is independent and the whole
// trial repeats exactly for the same trial seed (splitmix64).
std::uint64_t deriveSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

std::string mm(const Vec3& x) {
  return fmt("(%.0f, %.0f, %.0f) mm", 1e3 * x.x(), 1e3 * x.y(), 1e3 * x.z());
}

/// Runs one trial; the state of Algorithm 1 lives here.
class TrialRunner {
 public:
  TrialRunner(Engine& engine, const TrialOptions& options)
      : e_(engine), c_(engine.config()), o_(options), map_(c_.map) {}

  TrialResult run() {
    const auto t0 = Clock::now();
    r_.seed = o_.seed;
    try {
      setUp();
      loop(t0);
    } catch (const std::exception& ex) {
      finish(TrialOutcome::fault, ex.what());
    }
    r_.disturbances = e_.hardware ? e_.hardware->disturbances() : 0;
    if (r_.disturbances > 0 && r_.outcome == TrialOutcome::grasped) {
      // A grasp that succeeded after the object was knocked does not count as clean.
      r_.outcome = TrialOutcome::object_disturbed;
      r_.reason = "the object was touched before the fingers closed";
    }
    r_.elapsed_s = secondsSince(t0);
    log(fmt("outcome: %s (%s); %d probe%s, %.2f s", toString(r_.outcome), r_.reason.c_str(),
            r_.probes, r_.probes == 1 ? "" : "s", r_.elapsed_s));
    if (!o_.record_dir.empty())
      writeTrialJson(r_, (fs::path(o_.record_dir) / "trial.json").string());
    return r_;
  }

 private:
  void log(const std::string& line) const {
    if (o_.log) o_.log(line);
  }

  void finish(TrialOutcome outcome, std::string reason) {
    r_.outcome = outcome;
    r_.reason = std::move(reason);
    done_ = true;
  }

  void setUp() {
    if (!e_.hardware)
      throw Error("the config names no hardware; add a `hardware:` section (e.g. name: sim)");
    if (!e_.depth_sensor)
      throw Error("the config names no depth sensor; add `depth_sensor: {name: kinect}`");
    if (!e_.planner)
      throw Error("the config names no grasp planner; add `planner: {name: weighted_pca}`");
    if (!e_.stability)
      throw Error("the config names no stability metric; add `stability: {name: knn_mean}`");
    if (!o_.record_dir.empty()) fs::create_directories(o_.record_dir);

    auto& hw = e_.hardware;
    HardwareContext ctx;
    ctx.depth = &e_.depth_sensor.get();
    ctx.pretouch = e_.pretouch_sensor ? &e_.pretouch_sensor.get() : nullptr;
    ctx.gripper = c_.gripper;
    ctx.seed = deriveSeed(o_.seed, 0);
    ctx.workspace = c_.workspace;
    expectOk(hw.call([&](Hardware& h) { return h.configure(ctx); }), "configure");
    expectOk(hw.call([&](Hardware& h) { return h.activate(); }), "activate");
    expectOk(hw.call([&](Hardware& h) { return h.beginTrial(o_.seed); }), "beginTrial");

    // Several frames, as the sensor streams them; segmentation and priors use the last.
    DepthFrame frame;
    ScanStats scan;
    for (int k = 0; k < c_.loop.depth_frames; ++k) {
      auto t = Clock::now();
      frame = hw.call([&](Hardware& h) { return h.captureDepth(); });
      r_.setup_times.capture_s += secondsSince(t);
      t = Clock::now();
      scan = e_.depth_sensor.call(
          [&](DepthSensor& d) { return d.integrate(frame, c_.workspace, map_); });
      r_.setup_times.integrate_s += secondsSince(t);
    }
    r_.frame_returns = frame.validCount();
    r_.cells_after_depth = map_.cellsAbove(0.5 + 1e-9);
    sensed_ = occupiedCells(map_);

    auto t = Clock::now();
    if (o_.segmenter) {
      seg_ = o_.segmenter(frame);
    } else {
      TabletopParams tp;
      tp.workspace = c_.workspace;
      seg_ = segmentTabletop(frame, tp);
    }
    r_.setup_times.segment_s = secondsSince(t);
    if (!seg_.table_found)
      throw Error("no table found in the depth frame; is the camera looking at the table?");

    t = Clock::now();
    for (auto& prior : e_.priors)
      prior.call([&](ShapePrior& p) { return p.apply(frame, seg_, map_); });
    r_.setup_times.priors_s = secondsSince(t);
    r_.cells_after_priors = map_.cellsAbove(0.5 + 1e-9);
    log(
        fmt("depth: %d frame%s, %zu returns, %zu points used, %zu cells updated (last frame); "
            "table at z = %.3f m, %zu "
            "object(s); "
            "cells p>0.5: %zu after depth, %zu after priors (capture %.0f ms, integrate %.0f ms, "
            "segment %.0f ms, "
            "priors %.0f ms)",
            c_.loop.depth_frames, c_.loop.depth_frames == 1 ? "" : "s", r_.frame_returns,
            scan.points_used, scan.cells_updated, -seg_.table.offset_m / seg_.table.normal.z(),
            seg_.object_pixels.size(), r_.cells_after_depth, r_.cells_after_priors,
            1e3 * r_.setup_times.capture_s, 1e3 * r_.setup_times.integrate_s,
            1e3 * r_.setup_times.segment_s, 1e3 * r_.setup_times.priors_s));
  }

  void expectOk(HardwareStatus s, const char* what) {
    if (s != HardwareStatus::ok)
      throw Error(std::string("hardware ") + what + " returned " + toString(s) + ": " +
                  e_.hardware->lastError());
  }

  // A home pose above the pregrasp, from which every approach starts.
  static Pose homeFor(const GraspCandidate& g) {
    Pose home = g.world_T_pregrasp;
    home.translation() += Vec3(0, 0, 0.15);
    return home;
  }

  /// Whether the gripper can go home -> pregrasp -> grasp; why not, or "" when it can.
  std::string graspBlocked(const GraspCandidate& g, StageTimes& times) {
    if (!e_.motion) return "";
    const auto t = Clock::now();
    std::string why = e_.motion.call([&](MotionChecker& m) {
      const MotionPlan plan = m.planPath(homeFor(g), g.world_T_pregrasp, g.opening_m);
      if (!plan.found) return "no free path to the pregrasp: " + plan.reason;
      std::string seg;
      if (!m.segmentFree(g.world_T_pregrasp, g.world_T_tool, g.opening_m, &seg))
        return "approach blocked: " + seg;
      return std::string();
    });
    times.motion_s += secondsSince(t);
    return why;
  }

  ProbeRecord probe(const ProbeMotion& motion) {
    ProbeRecord rec;
    rec.finger = motion.finger;
    rec.motion = motion;
    auto decoder = e_.pretouch_sensor->makeDecoder();
    rec.result = e_.hardware.call([&](Hardware& h) {
      return h.probe(motion, [&](const RawReading& reading) {
        const PretouchMeasurement m = decoder->push(reading);
        if (m.status != PretouchMeasurement::Status::ok) return false;
        ++rec.measurements;
        if (rec.nearest_estimate_m < 0 || m.distance_m < rec.nearest_estimate_m)
          rec.nearest_estimate_m = m.distance_m;
        rec.cells_updated +=
            e_.pretouch_sensor.call([&](PretouchSensor& s) { return s.integrate(m, map_); });
        if (m.detected) {
          // The surface the sensor found, where its model puts it: seen, not inferred.
          CellKey k;
          const Vec3 at = m.world_T_sensor.translation() +
                          m.distance_m * m.world_T_sensor.linear().col(2).normalized();
          if (at.allFinite() && map_.keyOf(at, &k)) sensed_.insert(k);
        }
        return m.detected;
      });
    });
    return rec;
  }

  void record(const IterationRecord& it, const ProbabilisticCloud& cloud) const {
    if (o_.record_dir.empty()) return;
    const std::string base = (fs::path(o_.record_dir) / fmt("iter_%02d", it.index)).string();
    map_.save(base + "_map.bt");
    map_.save(base + "_map.ot");
    savePcd(cloud, base + "_cloud.pcd");
  }

  // ---- Algorithm 1, one step a function ----------------------------------------------------

  /// What one step of the loop decided.
  enum class Verdict {
    ended,        ///< The trial has its outcome (a grasp was executed, or a bound was reached).
    probed,       ///< At least one probe ran: plan again on the updated map.
    unreachable,  ///< The candidate cannot be reached: try the next one.
    unprobeable,  ///< Its weak contacts cannot be probed: try the next one.
  };

  /// Why the candidates of an iteration were all passed over.
  struct PassOver {
    bool unprobeable = false;  ///< Some candidate had weak contacts that could not be probed,
    bool unreached = false;    ///< and at least one of those had not been probed before.
  };

  /// Step: the planner on the current cloud; the motion checker sees the current map.
  GraspCandidates planCandidates(const ProbabilisticCloud& cloud, IterationRecord& it) {
    const auto t = Clock::now();
    GraspCandidates cands =
        e_.planner.call([&](GraspPlanner& p) { return p.plan(cloud, c_.gripper, seg_.table); });
    it.times.plan_s = secondsSince(t);
    it.candidates = cands.size();
    const auto kept = std::min<std::size_t>(cands.size(), maxCandidates());
    it.ranking.assign(cands.begin(), cands.begin() + static_cast<std::ptrdiff_t>(kept));
    if (e_.motion)
      e_.motion.call([&](MotionChecker& m) {
        m.setEnvironment(map_, seg_.table, c_.gripper);
        return 0;
      });
    return cands;
  }

  std::size_t maxCandidates() const { return static_cast<std::size_t>(c_.loop.max_candidates); }

  StabilityResult stabilityOf(const GraspCandidate& g, const ProbabilisticCloud& cloud,
                              IterationRecord& it) {
    const auto t = Clock::now();
    StabilityResult st =
        e_.stability.call([&](StabilityMetric& m) { return m.evaluate(g, c_.gripper, cloud); });
    it.times.stability_s += secondsSince(t);
    return st;
  }

  /// Inclusive, with the map's float precision: one Kinect hit gives exactly p_hit = 0.7 = the
  /// paper's s_t, which must count as sensed.
  bool weak(double s) const { return s < c_.loop.stability_threshold - 1e-6; }

  /// Step: execute a grasp and judge it.
  Verdict grasp(const GraspCandidate& g, IterationRecord& it) {
    const auto t = Clock::now();
    r_.grasp = e_.hardware.call([&](Hardware& h) { return h.executeGrasp(g); });
    it.times.grasp_s = secondsSince(t);
    r_.grasp_executed = true;
    if (r_.grasp.disturbed)
      finish(TrialOutcome::object_disturbed, r_.grasp.reason);
    else if (r_.grasp.success)
      finish(TrialOutcome::grasped, r_.grasp.reason);
    else
      finish(TrialOutcome::failed_grasp, r_.grasp.reason);
    return Verdict::ended;
  }

  /// Step: one candidate: reachable? stable? then grasp it, or probe its weak contacts.
  Verdict tryCandidate(std::size_t k, const GraspCandidate& g, ProbabilisticCloud& cloud,
                       IterationRecord& it, PassOver& pass) {
    const std::string tag = fmt("#%zu %s", k + 1, g.family.c_str());
    if (const std::string why = graspBlocked(g, it.times); !why.empty()) {
      it.rejected.push_back(tag + ": " + why);
      return Verdict::unreachable;
    }
    const StabilityResult st = stabilityOf(g, cloud, it);
    it.has_candidate = true;
    it.candidate = g;
    it.stability = st;
    const double sl = st[Finger::left].s, sr = st[Finger::right].s,
                 s_t = c_.loop.stability_threshold;
    if (!weak(sl) && !weak(sr)) {
      log(fmt("iteration %d: candidate %s (score %.3f), s_left %.2f s_right %.2f >= %.2f: grasp",
              it.index, tag.c_str(), g.score, sl, sr, s_t));
      return grasp(g, it);
    }
    if (!e_.pretouch_sensor || r_.probes >= c_.loop.max_probes) {
      const std::string bound = !e_.pretouch_sensor
                                    ? "no pretouch sensor configured"
                                    : fmt("max_probes %d reached", c_.loop.max_probes);
      if (c_.loop.best_effort_grasp) {
        log(fmt("iteration %d: %s; best-effort grasp of candidate %s (s_left %.2f s_right %.2f)",
                it.index, bound.c_str(), tag.c_str(), sl, sr));
        return grasp(g, it);
      }
      finish(TrialOutcome::no_stable_grasp,
             bound + fmt(" with s_left %.2f s_right %.2f below %.2f", sl, sr, s_t));
      return Verdict::ended;
    }
    return probeWeakContacts(tag, g, st, cloud, it, pass);
  }

  /// The probe of finger `f`'s contact the probe planner chooses: new and clear.
  ProbePlan planProbe(const ProbePlanner& planner, const GraspCandidate& g, Finger f,
                      const FingerStability& fs, const ProbabilisticCloud& cloud,
                      IterationRecord& it) {
    const auto t = Clock::now();
    ProbePlan plan = e_.motion ? e_.motion.call([&](MotionChecker& m) {
      return planner.choose(g, f, fs, cloud, probed_, &m, homeFor(g));
    })
                               : planner.choose(g, f, fs, cloud, probed_, nullptr, homeFor(g));
    it.times.motion_s += secondsSince(t);
    return plan;
  }

  /// Step: probe the candidate's weak contacts, the weakest first. After each probe the cloud is
  /// rebuilt from the updated map and the other contact weighed again: a probe that confirmed the
  /// surface there spares the second probe, and the second aims at the surface as it now stands.
  Verdict probeWeakContacts(const std::string& tag, const GraspCandidate& g, StabilityResult st,
                            ProbabilisticCloud& cloud, IterationRecord& it, PassOver& pass) {
    std::vector<Finger> order{Finger::left, Finger::right};
    if (st[Finger::right].s < st[Finger::left].s) std::swap(order[0], order[1]);
    const ProbePlanner planner(c_.loop, c_.gripper, map_.resolution(), seg_.table.normal);
    std::vector<ProbeRecord> probes;
    bool any_run = false;
    for (Finger f : order) {
      if (!weak(st[f].s)) continue;
      if (r_.probes >= c_.loop.max_probes) break;
      const ProbePlan plan = planProbe(planner, g, f, st[f], cloud, it);
      if (!plan.ok) {
        pass.unreached = pass.unreached || !plan.repeat;
        ProbeRecord skipped;
        skipped.finger = f;
        skipped.motion = plan.motion;
        skipped.skipped = plan.why_not;
        probes.push_back(skipped);
        continue;
      }
      const auto t = Clock::now();
      ProbeRecord rec = probe(plan.motion);
      it.times.probe_s += secondsSince(t);
      rec.why =
          fmt("candidate %s: s_%s %.2f < s_t %.2f (%zu cells weighed); aimed where the %s "
              "pad would first meet the cloud",
              tag.c_str(), toString(f), st[f].s, c_.loop.stability_threshold, st[f].support_points,
              toString(f));
      const std::string limited = plan.limited_by.empty()
                                      ? std::string()
                                      : fmt("travel limited to %.1f mm by %s",
                                            1e3 * plan.motion.travel_m, plan.limited_by.c_str());
      if (!limited.empty()) rec.why += "; " + limited;
      ++r_.probes;
      any_run = true;
      probed_.push_back(plan.motion);
      log(
          fmt("iteration %d: candidate %s, s_%s %.2f < %.2f: probe toward %s: %s after %.1f mm%s, "
              "%d estimates, %zu cells updated",
              it.index, tag.c_str(), toString(f), st[f].s, c_.loop.stability_threshold,
              mm(plan.motion.target_m).c_str(), detectionText(rec).c_str(),
              1e3 * rec.result.travelled_m, limited.empty() ? "" : (" (" + limited + ")").c_str(),
              rec.measurements, rec.cells_updated));
      probes.push_back(rec);
      if (rec.result.disturbed) {
        it.probes = probes;
        finish(TrialOutcome::object_disturbed, "a probe touched the object: " + rec.result.detail);
        return Verdict::ended;
      }
      // The map changed where the probe went: what the other finger stands on may have too.
      cloud = objectCloud(map_, seg_.table, c_.workspace, &sensed_);
      st = stabilityOf(g, cloud, it);
    }
    if (!any_run) {
      pass.unprobeable = true;
      for (const auto& p : probes)
        it.rejected.push_back(tag + ": " + toString(p.finger) + " probe: " + p.skipped);
      return Verdict::unprobeable;
    }
    it.probes = probes;
    return Verdict::probed;
  }

  static std::string detectionText(const ProbeRecord& rec) {
    if (rec.result.detected) return "surface at " + mm(rec.result.detection_point_m);
    if (rec.nearest_estimate_m < 0) return "nothing";
    return fmt("nothing (nearest estimate %.1f mm)", 1e3 * rec.nearest_estimate_m);
  }

  /// Step: when every candidate of an iteration was passed over, the trial ends; why.
  void endPassedOver(const GraspCandidates& cands, const PassOver& pass) {
    if (cands.empty())
      finish(TrialOutcome::no_stable_grasp, "the planner found no candidate");
    else if (pass.unprobeable && pass.unreached)
      finish(TrialOutcome::no_reachable_probe, "no candidate's weak contact could be probed");
    else if (pass.unprobeable)
      finish(TrialOutcome::no_stable_grasp,
             "every weak contact left was probed before and is still below s_t");
    else
      finish(TrialOutcome::no_stable_grasp, "no candidate was reachable");
  }

  /// One pass of the loop: plan, then the candidates best first until one is grasped or probed.
  void iterate(int index) {
    IterationRecord it;
    it.index = index;
    ProbabilisticCloud cloud = objectCloud(map_, seg_.table, c_.workspace, &sensed_);
    it.cloud_points = cloud.size();
    it.cloud_mass = cloud.mass();
    // The record keeps the cloud the planner saw (probes rebuild `cloud` as they go).
    const ProbabilisticCloud planned_on = o_.record_dir.empty() ? ProbabilisticCloud{} : cloud;
    GraspCandidates cands;
    PassOver pass;
    Verdict v = Verdict::unreachable;
    try {
      cands = planCandidates(cloud, it);
      for (std::size_t k = 0; k < std::min(cands.size(), maxCandidates()); ++k) {
        v = tryCandidate(k, cands[k], cloud, it, pass);
        if (v == Verdict::ended || v == Verdict::probed) break;
      }
    } catch (...) {
      // A fault in the middle of an iteration (a plugin that throws, hardware that fails) keeps
      // what the iteration did so far in the record: its candidates, probes and times.
      r_.iterations.push_back(it);
      throw;
    }
    log(
        fmt("iteration %d: %zu cloud points (mass %.0f), %zu candidates, %zu rejected; plan %.1f "
            "ms, stability %.2f ms, motion %.1f ms, probes %.0f ms",
            it.index, it.cloud_points, it.cloud_mass, it.candidates, it.rejected.size(),
            1e3 * it.times.plan_s, 1e3 * it.times.stability_s, 1e3 * it.times.motion_s,
            1e3 * it.times.probe_s));
    for (const auto& rej : it.rejected) log("  passed over " + rej);
    r_.iterations.push_back(it);
    record(it, planned_on);
    if (v == Verdict::unreachable || v == Verdict::unprobeable) endPassedOver(cands, pass);
  }

  void loop(Clock::time_point t0) {
    for (int i = 0; i < c_.loop.max_iterations && !done_; ++i) {
      if (secondsSince(t0) > c_.loop.time_budget_s) {
        finish(TrialOutcome::no_stable_grasp,
               fmt("time budget of %.0f s used up", c_.loop.time_budget_s));
        break;
      }
      if (interruptRequested()) {
        finish(TrialOutcome::fault, std::string("interrupted (") + interruptName() +
                                        ") before iteration " + std::to_string(i + 1));
        break;
      }
      iterate(i + 1);
    }
    if (!done_)
      finish(TrialOutcome::no_stable_grasp,
             fmt("max_iterations %d reached", c_.loop.max_iterations));
  }

  Engine& e_;
  const Config& c_;
  const TrialOptions& o_;
  OccupancyMap map_;
  TabletopSegmentation seg_;
  TrialResult r_;
  std::vector<ProbeMotion> probed_;  ///< Every probe run so far.
  /// The cells a sensor saw occupied: the depth camera's before the priors, and each probe's
  /// detected surface.
  CellKeySet sensed_;
  bool done_ = false;
};

}  // namespace

CellKeySet occupiedCells(const OccupancyMap& map) {
  CellKeySet keys;
  CellKey k;
  for (const auto& p : map.probabilisticCloud(0.5 + 1e-9).points)
    if (map.keyOf(p.position_m, &k)) keys.insert(k);
  return keys;
}

ProbabilisticCloud objectCloud(const OccupancyMap& map, const TablePlane& table,
                               const Box& workspace, const CellKeySet* sensed) {
  ProbabilisticCloud all = map.probabilisticCloud(0.5 + 1e-9), out;
  out.resolution_m = all.resolution_m;
  out.provenance = sensed != nullptr;
  const bool crop = !(workspace.min_m == workspace.max_m);
  // Cells whose centre lies within about a cell of the table belong to the table itself.
  const double min_height = 1.5 * map.resolution();
  for (const auto& p : all.points) {
    if (crop && !workspace.contains(p.position_m)) continue;
    if (table.height(p.position_m) < min_height) continue;
    out.points.push_back(p);
    CellKey k;
    if (sensed && map.keyOf(p.position_m, &k)) out.points.back().sensed = sensed->count(k) > 0;
  }
  return out;
}

std::uint64_t hardwareSeedFor(std::uint64_t trial_seed) {
  return deriveSeed(trial_seed, 0);
}

TrialResult runTrial(Engine& engine, const TrialOptions& options) {
  return TrialRunner(engine, options).run();
}

}  // namespace pretouch
