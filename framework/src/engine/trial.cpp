#include "pretouch/engine/trial.hpp"
#include "pretouch/engine/trial_record.hpp"

#include <algorithm>
#include <chrono>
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

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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
    r_.elapsed_s = since(t0);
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
    expectOk(hw.call([&](Hardware& h) { return h.configure(ctx); }), "configure");
    expectOk(hw.call([&](Hardware& h) { return h.activate(); }), "activate");
    expectOk(hw.call([&](Hardware& h) { return h.beginTrial(o_.seed); }), "beginTrial");

    // Several frames, as the sensor streams them; segmentation and priors use the last.
    DepthFrame frame;
    ScanStats scan;
    for (int k = 0; k < c_.loop.depth_frames; ++k) {
      auto t = Clock::now();
      frame = hw.call([&](Hardware& h) { return h.captureDepth(); });
      r_.setup_times.capture_s += since(t);
      t = Clock::now();
      scan = e_.depth_sensor.call(
          [&](DepthSensor& d) { return d.integrate(frame, c_.workspace, map_); });
      r_.setup_times.integrate_s += since(t);
    }
    r_.frame_returns = frame.validCount();
    r_.cells_after_depth = map_.cellsAbove(0.5 + 1e-9);

    auto t = Clock::now();
    if (o_.segmenter) {
      seg_ = o_.segmenter(frame);
    } else {
      TabletopParams tp;
      tp.workspace = c_.workspace;
      seg_ = segmentTabletop(frame, tp);
    }
    r_.setup_times.segment_s = since(t);
    if (!seg_.table_found)
      throw Error("no table found in the depth frame; is the camera looking at the table?");

    t = Clock::now();
    for (auto& prior : e_.priors)
      prior.call([&](ShapePrior& p) { return p.apply(frame, seg_, map_); });
    r_.setup_times.priors_s = since(t);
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

  /// Whether the gripper can go home -> pregrasp -> grasp; `why` when not.
  bool graspReachable(const GraspCandidate& g, std::string* why, StageTimes& times) {
    if (!e_.motion) return true;
    const auto t = Clock::now();
    bool ok = e_.motion.call([&](MotionChecker& m) {
      const MotionPlan plan = m.planPath(homeFor(g), g.world_T_pregrasp, g.opening_m);
      if (!plan.found) {
        *why = "no free path to the pregrasp: " + plan.reason;
        return false;
      }
      std::string seg;
      if (!m.segmentFree(g.world_T_pregrasp, g.world_T_tool, g.opening_m, &seg)) {
        *why = "approach blocked: " + seg;
        return false;
      }
      return true;
    });
    times.motion_s += since(t);
    return ok;
  }

  /// How the closed fingertips' end faces, moving from `world_T_sensor` along the sensor's z for
  /// `travel_m`, would meet `cloud`: the distance at which the probing finger's face meets its
  /// first cell and the other finger's face meets its first (travel + a cell when none), and the
  /// lateral offset (sensor y, across the face) of the probing finger's leading cells (those
  /// within half a cell of its first). The sensor's own finger spans sensor x within half a
  /// finger thickness of 0; the other finger lies on the side `other_sign` (sensor x).
  struct FaceContact {
    double own_first_m, other_first_m, lateral_m;
  };
  FaceContact faceContact(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                          double other_sign, double travel_m) const {
    const Vec3 o = world_T_sensor.translation();
    const Eigen::Matrix3d R = world_T_sensor.linear();
    const double cell = map_.resolution(), t = c_.gripper.finger_thickness_m;
    const double half_y = 0.5 * c_.gripper.finger_height_m + 0.5 * cell;
    FaceContact out{travel_m + cell, travel_m + cell, 0.0};
    std::vector<Vec3> own;  // sensor frame
    for (const auto& p : cloud.points) {
      const Vec3 v = R.transpose() * (p.position_m - o);
      if (v.z() < -cell || v.z() > travel_m + cell || std::abs(v.y()) > half_y) continue;
      const double x = other_sign * v.x();  // positive toward the other finger
      if (std::abs(x) <= 0.5 * t + 0.5 * cell) {
        own.push_back(v);
        out.own_first_m = std::min(out.own_first_m, v.z());
      } else if (x > 0.0 && x <= 1.5 * t + 0.5 * cell) {
        out.other_first_m = std::min(out.other_first_m, v.z());
      }
    }
    double sum = 0.0;
    int n = 0;
    for (const Vec3& v : own)
      if (v.z() < out.own_first_m + 0.5 * cell) sum += v.y(), ++n;
    if (n > 0) out.lateral_m = sum / n;
    return out;
  }

  /// Where the finger `f` of `g`, closing, would first meet the believed surface: of the cloud
  /// cells in the finger's sweep (its whole length and height, between the fingers), the
  /// outermost along the closing direction, ties broken toward the pad centre. On a rounded
  /// object this is the tangent point wherever the pad lies, so a probe aimed there meets the
  /// surface face on. Without a cell in the sweep, the planner's contact.
  Vec3 firstTouch(const GraspCandidate& g, Finger f, const ProbabilisticCloud& cloud) const {
    const GripperModel& gm = c_.gripper;
    const Pose tool_T_world = g.world_T_tool.inverse();
    const Box sweep = gm.closingRegion(g.opening_m);
    const double sign = f == Finger::left ? 1.0 : -1.0, tie = 0.25 * map_.resolution();
    double best = -std::numeric_limits<double>::infinity(), best_d = best;
    Vec3 out = g.contacts_world[f == Finger::left ? 0 : 1];
    for (int pass = 0; pass < 2; ++pass)
      for (const auto& p : cloud.points) {
        const Vec3 q = tool_T_world * p.position_m;
        if (!sweep.contains(q)) continue;
        const double y = sign * q.y();
        if (pass == 0) {
          best = std::max(best, y);
        } else if (y >= best - tie) {
          const double d = -std::hypot(q.x() - gm.pad_centre_x_m, q.z());
          if (d > best_d) best_d = d, out = p.position_m;
        }
      }
    return out;
  }

  /// Whether a sensed cell (p >= probe_obstacle_min_p) lies on the sensor's axis where the
  /// travel from `world_T_sensor` is blocked after `blocked_m`.
  bool sensedCellOnAxis(const ProbabilisticCloud& cloud, const Pose& world_T_sensor,
                        double blocked_m) const {
    const Vec3 o = world_T_sensor.translation();
    const Eigen::Matrix3d R = world_T_sensor.linear();
    const double cell = map_.resolution();
    for (const auto& p : cloud.points) {
      if (p.p < c_.loop.probe_obstacle_min_p) continue;
      const Vec3 v = R.transpose() * (p.position_m - o);
      if (v.z() > blocked_m - cell && v.z() < blocked_m + 2 * cell &&
          std::hypot(v.x(), v.y()) <= 0.75 * cell)
        return true;
    }
    return false;
  }

  /// The probe of one finger toward its contact area, or why it cannot be run.
  ///
  /// As in the paper, the probe points along the grasp's closing direction at the contact area
  /// and starts backed off from it. The gripper probes fingertip first, closed, with the other
  /// finger above the probing one: the sensor at the fingertip is then the leading point of the
  /// gripper, so on any shape the sensor comes near the surface before anything else reaches it
  /// (probing sideways with the pad, a flat finger meets a curved surface away from its sensor).
  bool planProbe(const GraspCandidate& g, Finger f, const FingerStability& fs,
                 const ProbabilisticCloud& cloud, ProbeMotion* motion, std::string* why,
                 bool* repeat, StageTimes& times) {
    *repeat = false;
    const Eigen::Matrix3d R = g.world_T_tool.linear();
    const Vec3 dir = (R * GripperModel::closingDirection(f)).normalized();
    Vec3 target = c_.loop.probe_target == "knn_centroid" ? fs.contact_centroid_m
                  : c_.loop.probe_target == "contact" ? g.contacts_world[f == Finger::left ? 0 : 1]
                                                      : firstTouch(g, f, cloud);
    // Fingertip first and closed, the other finger beside the probing one along the table
    // normal (a vertical probe: along the grasp's approach), above or below: whichever keeps it
    // further behind the probing finger on the believed surface. The sensor stays at the
    // contact's height and moves across its face onto the middle of the cells that face would
    // meet first, so the sensor is the first part of the gripper near the believed surface.
    Vec3 up = seg_.table.normal.normalized();
    up -= up.dot(dir) * dir;
    if (up.norm() < 0.2) up = -g.approach_dir - (-g.approach_dir).dot(dir) * dir;
    up.normalize();
    const double opening = c_.gripper.min_opening_m;
    const Pose tool_T_sensor = c_.gripper.toolTSensor(f, opening);
    const double start_dist = c_.loop.probe_backoff_m;
    const double travel = start_dist + c_.loop.probe_overshoot_m;
    // The left finger is on tool +y, the right on -y: seen from the probing finger's sensor
    // (sensor x = tool y), the other finger lies toward sensor -x (left probing) or +x (right).
    const double other_sign = f == Finger::left ? -1.0 : 1.0;
    Pose best_sensor;
    double best_margin = -std::numeric_limits<double>::infinity();
    for (const double side : {1.0, -1.0}) {  // the other finger above, then below
      const Vec3 other_dir = side * up;
      const Vec3 tool_y = other_sign * other_dir;
      Pose world_T_tool = Pose::Identity();
      world_T_tool.linear().col(0) = dir;
      world_T_tool.linear().col(1) = tool_y;
      world_T_tool.linear().col(2) = dir.cross(tool_y);
      Pose world_T_sensor = world_T_tool * tool_T_sensor;
      Vec3 aim = target;
      FaceContact fc{};
      for (int k = 0; k < 3; ++k) {  // the leading cells shift as the face moves across
        world_T_sensor.translation() = aim - start_dist * dir;
        fc = faceContact(cloud, world_T_sensor, other_sign, travel);
        aim += fc.lateral_m * world_T_sensor.linear().col(1);
      }
      world_T_sensor.translation() = aim - start_dist * dir;
      fc = faceContact(cloud, world_T_sensor, other_sign, travel);
      const double margin = fc.other_first_m - fc.own_first_m;
      if (margin > best_margin + 1e-9) best_margin = margin, best_sensor = world_T_sensor;
    }
    const Pose world_T_sensor = best_sensor;
    const Pose world_T_tool = world_T_sensor * tool_T_sensor.inverse();
    target = world_T_sensor.translation() + start_dist * dir;
    motion->finger = f;
    motion->opening_m = opening;
    motion->direction = dir;
    motion->target_m = target;
    motion->travel_m = travel;
    motion->speed_m_per_s = c_.loop.probe_speed_m_per_s;
    motion->world_T_sensor_start = world_T_sensor;
    // A probe repeated where one already ran tells nothing new: the map there already holds
    // what the sensor said. Passing over it lets the loop try another candidate.
    const double same_m = 1.5 * map_.resolution();
    for (const ProbeMotion& done : probed_)
      if ((done.target_m - target).norm() < same_m && done.direction.dot(dir) > 0.95) {
        *why = "already probed there (within " + fmt("%.1f", 1e3 * same_m) + " mm)";
        *repeat = true;
        return false;
      }
    if (!e_.motion) return true;
    const auto t = Clock::now();
    bool ok = e_.motion.call([&](MotionChecker& m) {
      std::string seg;
      // To the probe start the gripper keeps clear of hypothesised cells too.
      const MotionPlan plan = m.planPath(homeFor(g), world_T_tool, opening);
      if (!plan.found) {
        *why = "no free path to the probe start: " + plan.reason;
        return false;
      }
      // The probe is meant to enter cells that are only hypothesised: while it travels, only
      // sensed cells block. Travel as far as the gripper stays clear of those (the free extent,
      // found by bisection), and give up if that does not bring the sensor near the contact area.
      struct Threshold {
        MotionChecker& m;
        double saved;
        Threshold(MotionChecker& mc, double p) : m(mc), saved(mc.obstacleThreshold()) {
          m.setObstacleThreshold(p);
        }
        ~Threshold() { m.setObstacleThreshold(saved); }
      } sensed_only(m, c_.loop.probe_obstacle_min_p);
      auto freeTo = [&](double d) {
        Pose end = world_T_tool;
        end.translation() += d * dir;
        return m.segmentFree(world_T_tool, end, opening, &seg);
      };
      double free_m = motion->travel_m;
      if (!freeTo(free_m)) {
        double lo = 0.0, hi = free_m;
        for (int k = 0; k < 10; ++k) (freeTo(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
        // A sensed cell can stand up to a cell in front of the surface it saw (depth noise). When
        // the cell in the way lies on the sensor's axis, the sensor will report that surface
        // before the fingertip reaches it: go on into it by the allowance. Off the axis, another
        // part of the fingertip would meet it first: stop.
        if (sensedCellOnAxis(cloud, world_T_sensor, lo))
          free_m = std::min(free_m, lo + c_.loop.probe_sensed_allowance_m);
        else
          free_m = lo;
      }
      // Only the probing fingertip carries the sensor: the palm and the other finger must not
      // reach even a hypothesised cell (it may be glass), or they would touch unannounced.
      const Finger other = f == Finger::left ? Finger::right : Finger::left;
      // Half a cell more than the cells' own extent: a cell's p says little about where in the
      // cell the surface is, and a believed cell may sit a cell off the true surface.
      const Vec3 margin = Vec3::Constant(0.5 * map_.resolution());
      for (Box part : {c_.gripper.palm, c_.gripper.fingerBox(other, opening)}) {
        part.min_m -= margin, part.max_m += margin;
        free_m =
            std::min(free_m, sweepClearance(cloud, world_T_tool, part, dir, sensed_only.saved));
      }
      if (free_m < 0.5 * start_dist) {
        freeTo(motion->travel_m);
        *why = fmt("probe travel blocked after %.1f of %.1f mm: ", 1e3 * free_m, 1e3 * start_dist) +
               seg;
        return false;
      }
      motion->travel_m = free_m;
      return true;
    });
    times.motion_s += since(t);
    return ok;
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
        return m.detected;
      });
    });
    return rec;
  }

  void execute(const GraspCandidate& g, IterationRecord& it) {
    const auto t = Clock::now();
    r_.grasp = e_.hardware.call([&](Hardware& h) { return h.executeGrasp(g); });
    it.times.grasp_s = since(t);
    r_.grasp_executed = true;
    if (r_.grasp.disturbed)
      finish(TrialOutcome::object_disturbed, r_.grasp.reason);
    else if (r_.grasp.success)
      finish(TrialOutcome::grasped, r_.grasp.reason);
    else
      finish(TrialOutcome::failed_grasp, r_.grasp.reason);
  }

  void record(const IterationRecord& it, const ProbabilisticCloud& cloud) const {
    if (o_.record_dir.empty()) return;
    const std::string base = (fs::path(o_.record_dir) / fmt("iter_%02d", it.index)).string();
    map_.save(base + "_map.bt");
    map_.save(base + "_map.ot");
    savePcd(cloud, base + "_cloud.pcd");
  }

  void loop(Clock::time_point t0) {
    const double s_t = c_.loop.stability_threshold;
    for (int i = 0; i < c_.loop.max_iterations && !done_; ++i) {
      if (since(t0) > c_.loop.time_budget_s) {
        finish(TrialOutcome::no_stable_grasp,
               fmt("time budget of %.0f s used up", c_.loop.time_budget_s));
        break;
      }
      IterationRecord it;
      it.index = i + 1;
      auto t = Clock::now();
      const ProbabilisticCloud cloud = objectCloud(map_, seg_.table, c_.workspace);
      it.cloud_points = cloud.size();
      it.cloud_mass = cloud.mass();
      const GraspCandidates cands =
          e_.planner.call([&](GraspPlanner& p) { return p.plan(cloud, c_.gripper, seg_.table); });
      it.times.plan_s = since(t);
      it.candidates = cands.size();
      it.ranking.assign(
          cands.begin(),
          cands.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(
                              cands.size(), static_cast<std::size_t>(c_.loop.max_candidates))));
      if (e_.motion)
        e_.motion.call([&](MotionChecker& m) {
          m.setEnvironment(map_, seg_.table, c_.gripper);
          return 0;
        });

      // Candidates passed over because a weak contact could not be probed, and whether any of
      // those contacts is new (not merely probed before and still weak).
      bool acted = false, unprobeable = false, unreached = false;
      const std::size_t tries =
          std::min<std::size_t>(cands.size(), static_cast<std::size_t>(c_.loop.max_candidates));
      for (std::size_t k = 0; k < tries && !acted; ++k) {
        const GraspCandidate& g = cands[k];
        std::string why;
        if (!graspReachable(g, &why, it.times)) {
          it.rejected.push_back(fmt("#%zu %s: ", k + 1, g.family.c_str()) + why);
          continue;
        }
        t = Clock::now();
        const StabilityResult st =
            e_.stability.call([&](StabilityMetric& m) { return m.evaluate(g, c_.gripper, cloud); });
        it.times.stability_s += since(t);
        it.has_candidate = true;
        it.candidate = g;
        it.stability = st;
        std::vector<Finger> weak;
        for (Finger f : {Finger::left, Finger::right})
          // Inclusive, with the map's float precision: one Kinect hit gives exactly p_hit = 0.7 =
          // the paper's s_t, which must count as sensed.
          if (st[f].s < s_t - 1e-6) weak.push_back(f);
        if (weak.empty()) {
          log(
              fmt("iteration %d: candidate #%zu %s (score %.3f), s_left %.2f s_right %.2f >= %.2f: "
                  "grasp",
                  it.index, k + 1, g.family.c_str(), g.score, st[Finger::left].s,
                  st[Finger::right].s, s_t));
          execute(g, it);
          acted = true;
          break;
        }
        if (!e_.pretouch_sensor || r_.probes >= c_.loop.max_probes) {
          const std::string bound = !e_.pretouch_sensor
                                        ? "no pretouch sensor configured"
                                        : fmt("max_probes %d reached", c_.loop.max_probes);
          if (c_.loop.best_effort_grasp) {
            log(
                fmt("iteration %d: %s; best-effort grasp of candidate #%zu %s (s_left %.2f s_right "
                    "%.2f)",
                    it.index, bound.c_str(), k + 1, g.family.c_str(), st[Finger::left].s,
                    st[Finger::right].s));
            execute(g, it);
          } else {
            finish(TrialOutcome::no_stable_grasp,
                   bound + fmt(" with s_left %.2f s_right %.2f below %.2f", st[Finger::left].s,
                               st[Finger::right].s, s_t));
          }
          acted = true;
          break;
        }
        // Probe every weak finger this round that can be reached.
        std::vector<ProbeRecord> probes;
        for (Finger f : weak) {
          if (r_.probes >= c_.loop.max_probes) break;
          ProbeMotion motion;
          std::string pwhy;
          bool repeat = false;
          if (!planProbe(g, f, st[f], cloud, &motion, &pwhy, &repeat, it.times)) {
            unreached = unreached || !repeat;
            ProbeRecord skipped;
            skipped.finger = f;
            skipped.motion = motion;
            skipped.skipped = pwhy;
            probes.push_back(skipped);
            continue;
          }
          t = Clock::now();
          ProbeRecord rec = probe(motion);
          it.times.probe_s += since(t);
          ++r_.probes;
          probed_.push_back(motion);
          log(fmt(
              "iteration %d: candidate #%zu %s, s_%s %.2f < %.2f: probe toward %s: %s after "
              "%.1f mm, %d estimates, "
              "%zu cells updated",
              it.index, k + 1, g.family.c_str(), toString(f), st[f].s, s_t,
              mm(motion.target_m).c_str(),
              rec.result.detected
                  ? ("surface at " + mm(rec.result.detection_point_m)).c_str()
                  : (rec.nearest_estimate_m < 0
                         ? std::string("nothing")
                         : fmt("nothing (nearest estimate %.1f mm)", 1e3 * rec.nearest_estimate_m))
                        .c_str(),
              1e3 * rec.result.travelled_m, rec.measurements, rec.cells_updated));
          if (rec.result.disturbed) {
            probes.push_back(rec);
            it.probes = probes;
            finish(TrialOutcome::object_disturbed,
                   "a probe touched the object: " + rec.result.detail);
            acted = true;
            break;
          }
          probes.push_back(rec);
        }
        if (done_) break;
        const bool any_run = std::any_of(probes.begin(), probes.end(),
                                         [](const ProbeRecord& p) { return p.skipped.empty(); });
        if (!any_run) {
          unprobeable = true;
          for (const auto& p : probes)
            it.rejected.push_back(
                fmt("#%zu %s: %s probe: ", k + 1, g.family.c_str(), toString(p.finger)) +
                p.skipped);
          continue;  // try the next candidate
        }
        it.probes = probes;
        acted = true;
      }
      log(
          fmt("iteration %d: %zu cloud points (mass %.0f), %zu candidates, %zu rejected; plan %.1f "
              "ms, stability %.2f ms, "
              "motion %.1f ms, probes %.0f ms",
              it.index, it.cloud_points, it.cloud_mass, it.candidates, it.rejected.size(),
              1e3 * it.times.plan_s, 1e3 * it.times.stability_s, 1e3 * it.times.motion_s,
              1e3 * it.times.probe_s));
      for (const auto& rej : it.rejected) log("  passed over " + rej);
      r_.iterations.push_back(it);
      record(it, cloud);
      if (!acted && !done_) {
        if (cands.empty())
          finish(TrialOutcome::no_stable_grasp, "the planner found no candidate");
        else if (unprobeable && unreached)
          finish(TrialOutcome::no_reachable_probe, "no candidate's weak contact could be probed");
        else if (unprobeable)
          finish(TrialOutcome::no_stable_grasp,
                 "every weak contact left was probed before and is still below s_t");
        else
          finish(TrialOutcome::no_stable_grasp, "no candidate was reachable");
      }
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
  bool done_ = false;
};

}  // namespace

ProbabilisticCloud objectCloud(const OccupancyMap& map, const TablePlane& table,
                               const Box& workspace) {
  ProbabilisticCloud all = map.probabilisticCloud(0.5 + 1e-9), out;
  out.resolution_m = all.resolution_m;
  const bool crop = !(workspace.min_m == workspace.max_m);
  // Cells whose centre lies within about a cell of the table belong to the table itself.
  const double min_height = 1.5 * map.resolution();
  for (const auto& p : all.points) {
    if (crop && !workspace.contains(p.position_m)) continue;
    if (table.height(p.position_m) < min_height) continue;
    out.points.push_back(p);
  }
  return out;
}

TrialResult runTrial(Engine& engine, const TrialOptions& options) {
  return TrialRunner(engine, options).run();
}

}  // namespace pretouch
