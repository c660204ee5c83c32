#include "pretouch/engine/trial_record.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace pretouch {
namespace {

using nlohmann::json;

// ---- writing ------------------------------------------------------------------------------

json toJson(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

json toJson(const Pose& p) {
  const Eigen::Quaterniond q(p.linear());
  return {{"position_m", toJson(p.translation())},
          {"orientation_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
}

json toJson(const StageTimes& t) {
  return {
      {"capture_s", t.capture_s}, {"integrate_s", t.integrate_s}, {"segment_s", t.segment_s},
      {"priors_s", t.priors_s},   {"plan_s", t.plan_s},           {"stability_s", t.stability_s},
      {"motion_s", t.motion_s},   {"probe_s", t.probe_s},         {"grasp_s", t.grasp_s}};
}

json toJson(const GraspCandidate& g) {
  return {{"family", g.family},
          {"score", g.score},
          {"opening_m", g.opening_m},
          {"grasp", toJson(g.world_T_tool)},
          {"pregrasp", toJson(g.world_T_pregrasp)},
          {"approach_dir", toJson(g.approach_dir)},
          {"closing_axis", toJson(g.closing_axis)},
          {"contacts_m", {toJson(g.contacts_world[0]), toJson(g.contacts_world[1])}}};
}

json toJson(const FingerStability& f) {
  return {{"s", f.s},
          {"contact_centroid_m", toJson(f.contact_centroid_m)},
          {"support_points", f.support_points}};
}

json toJson(const ProbeRecord& p) {
  return {{"finger", toString(p.finger)},
          {"target_m", toJson(p.motion.target_m)},
          {"start", toJson(p.motion.world_T_sensor_start)},
          {"direction", toJson(p.motion.direction)},
          {"opening_m", p.motion.opening_m},
          {"travel_m", p.motion.travel_m},
          {"speed_m_per_s", p.motion.speed_m_per_s},
          {"skipped", p.skipped},
          {"completed", p.result.completed},
          {"detected", p.result.detected},
          {"detection_m", toJson(p.result.detection_point_m)},
          {"travelled_m", p.result.travelled_m},
          {"disturbed", p.result.disturbed},
          {"readings", p.result.readings},
          {"detail", p.result.detail},
          {"measurements", p.measurements},
          {"nearest_estimate_m", p.nearest_estimate_m},
          {"cells_updated", p.cells_updated},
          {"why", p.why}};
}

json toJson(const IterationRecord& it) {
  json j{{"index", it.index},           {"cloud_points", it.cloud_points},
         {"cloud_mass", it.cloud_mass}, {"candidates", it.candidates},
         {"rejected", it.rejected},     {"times", toJson(it.times)},
         {"ranking", json::array()},    {"probes", json::array()}};
  for (const auto& g : it.ranking) j["ranking"].push_back(toJson(g));
  if (it.has_candidate) {
    j["candidate"] = toJson(it.candidate);
    j["stability"] = {{"left", toJson(it.stability.finger[0])},
                      {"right", toJson(it.stability.finger[1])}};
  }
  for (const auto& p : it.probes) j["probes"].push_back(toJson(p));
  return j;
}

// ---- reading ------------------------------------------------------------------------------

/// Typed access to a record with errors that name the source and the key path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  const json& field(const json& obj, const char* key, const std::string& where) const {
    if (!obj.is_object()) fail(where, "is not an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(where, key), "is missing");
    return *it;
  }
  const json* optional(const json& obj, const char* key) const {
    if (!obj.is_object()) return nullptr;
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }
  double number(const json& obj, const char* key, const std::string& where) const {
    const json& v = field(obj, key, where);
    if (!v.is_number()) fail(join(where, key), "is not a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(join(where, key), "is not finite");
    return x;
  }
  double number(const json& obj, const char* key, const std::string& where, double dflt) const {
    return optional(obj, key) ? number(obj, key, where) : dflt;
  }
  template <class T>
  T count(const json& obj, const char* key, const std::string& where, T dflt) const {
    const json* v = optional(obj, key);
    if (!v) return dflt;
    if (!v->is_number_unsigned()) fail(join(where, key), "is not a non-negative integer");
    return v->get<T>();
  }
  bool boolean(const json& obj, const char* key, const std::string& where, bool dflt) const {
    const json* v = optional(obj, key);
    if (!v) return dflt;
    if (!v->is_boolean()) fail(join(where, key), "is not true/false");
    return v->get<bool>();
  }
  std::string text(const json& obj, const char* key, const std::string& where,
                   const char* dflt = nullptr) const {
    const json* v = dflt ? optional(obj, key) : &field(obj, key, where);
    if (!v) return dflt;
    if (!v->is_string()) fail(join(where, key), "is not a string");
    return v->get<std::string>();
  }
  Vec3 vec3(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number())
      fail(where, "is not [x, y, z]");
    const Vec3 out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!out.allFinite()) fail(where, "is not finite");
    return out;
  }
  Vec3 vec3(const json& obj, const char* key, const std::string& where) const {
    return vec3(field(obj, key, where), join(where, key));
  }
  Vec3 vec3(const json& obj, const char* key, const std::string& where, const Vec3& dflt) const {
    return optional(obj, key) ? vec3(obj, key, where) : dflt;
  }
  Pose pose(const json& obj, const char* key, const std::string& where) const {
    const json& p = field(obj, key, where);
    const std::string w = join(where, key);
    Pose out = Pose::Identity();
    out.translation() = vec3(p, "position_m", w);
    const json& q = field(p, "orientation_xyzw", w);
    if (!q.is_array() || q.size() != 4 ||
        !std::all_of(q.begin(), q.end(), [](const json& e) { return e.is_number(); }))
      fail(w + ".orientation_xyzw", "is not [x, y, z, w]");
    const Eigen::Quaterniond r(q[3].get<double>(), q[0].get<double>(), q[1].get<double>(),
                               q[2].get<double>());
    if (!r.coeffs().allFinite() || std::abs(r.norm() - 1.0) > 1e-6)
      fail(w + ".orientation_xyzw", "is not a unit quaternion");
    out.linear() = r.normalized().toRotationMatrix();
    return out;
  }
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error(source_ + ": " + (where.empty() ? "the record" : where) + " " + what +
                "; is this a trial record written by `pretouch run CONFIG --record DIR`?");
  }

 private:
  static std::string join(const std::string& where, const char* key) {
    return where.empty() ? key : where + "." + key;
  }
  std::string source_;
};

StageTimes readTimes(const Reader& r, const json& obj, const char* key, const std::string& w) {
  StageTimes t;
  const json* j = r.optional(obj, key);
  if (!j) return t;
  const std::string wt = w.empty() ? key : w + "." + key;
  t.capture_s = r.number(*j, "capture_s", wt, 0);
  t.integrate_s = r.number(*j, "integrate_s", wt, 0);
  t.segment_s = r.number(*j, "segment_s", wt, 0);
  t.priors_s = r.number(*j, "priors_s", wt, 0);
  t.plan_s = r.number(*j, "plan_s", wt, 0);
  t.stability_s = r.number(*j, "stability_s", wt, 0);
  t.motion_s = r.number(*j, "motion_s", wt, 0);
  t.probe_s = r.number(*j, "probe_s", wt, 0);
  t.grasp_s = r.number(*j, "grasp_s", wt, 0);
  return t;
}

GraspCandidate readCandidate(const Reader& r, const json& c, const std::string& w) {
  GraspCandidate g;
  g.family = r.text(c, "family", w);
  g.score = r.number(c, "score", w);
  g.opening_m = r.number(c, "opening_m", w, 0.0);
  g.world_T_tool = r.pose(c, "grasp", w);
  g.world_T_pregrasp = r.optional(c, "pregrasp") ? r.pose(c, "pregrasp", w) : g.world_T_tool;
  g.approach_dir = r.vec3(c, "approach_dir", w, g.world_T_tool.linear().col(0));
  g.closing_axis = r.vec3(c, "closing_axis", w, g.world_T_tool.linear().col(1));
  const json& cs = r.field(c, "contacts_m", w);
  if (!cs.is_array() || cs.size() != 2) r.fail(w + ".contacts_m", "is not two points");
  g.contacts_world[0] = r.vec3(cs[0], w + ".contacts_m[0]");
  g.contacts_world[1] = r.vec3(cs[1], w + ".contacts_m[1]");
  return g;
}

FingerStability readFinger(const Reader& r, const json& st, const char* key, const std::string& w) {
  FingerStability f;
  const json& v = r.field(st, key, w);
  const std::string wf = w + "." + key;
  if (v.is_number()) {  // records before the centroid was kept: only s
    f.s = r.number(st, key, w);
    return f;
  }
  f.s = r.number(v, "s", wf);
  f.contact_centroid_m = r.vec3(v, "contact_centroid_m", wf, Vec3::Zero());
  f.support_points = r.count<std::size_t>(v, "support_points", wf, 0);
  return f;
}

ProbeRecord readProbe(const Reader& r, const json& jp, const std::string& w) {
  ProbeRecord p;
  const std::string finger = r.text(jp, "finger", w);
  if (finger != "left" && finger != "right") r.fail(w + ".finger", "is neither left nor right");
  p.finger = finger == "left" ? Finger::left : Finger::right;
  p.motion.finger = p.finger;
  p.motion.world_T_sensor_start = r.pose(jp, "start", w);
  // The sensor's z axis is its line of travel (older records do not store the direction).
  p.motion.direction =
      r.vec3(jp, "direction", w, Vec3(p.motion.world_T_sensor_start.linear().col(2)));
  p.motion.target_m = r.vec3(jp, "target_m", w, p.motion.world_T_sensor_start.translation());
  p.motion.opening_m = r.number(jp, "opening_m", w, 0.0);
  p.motion.travel_m = r.number(jp, "travel_m", w);
  p.motion.speed_m_per_s = r.number(jp, "speed_m_per_s", w, p.motion.speed_m_per_s);
  // The reason a probe was not run ("" if it ran); older records: true/false.
  const json& sk = r.field(jp, "skipped", w);
  if (sk.is_string())
    p.skipped = sk.get<std::string>();
  else if (sk.is_boolean())
    p.skipped = sk.get<bool>() ? "skipped" : "";
  else
    r.fail(w + ".skipped", "is neither a reason nor true/false");
  p.result.completed = r.boolean(jp, "completed", w, p.skipped.empty());
  p.result.detected = r.boolean(jp, "detected", w, false);
  p.result.detection_point_m = r.vec3(jp, "detection_m", w, Vec3::Zero());
  p.result.travelled_m = r.number(jp, "travelled_m", w, 0.0);
  p.result.disturbed = r.boolean(jp, "disturbed", w, false);
  p.result.readings = r.count<int>(jp, "readings", w, 0);
  p.result.detail = r.text(jp, "detail", w, "");
  p.measurements = r.count<int>(jp, "measurements", w, 0);
  p.nearest_estimate_m = r.number(jp, "nearest_estimate_m", w, -1.0);
  p.cells_updated = r.count<std::size_t>(jp, "cells_updated", w, 0);
  p.why = r.text(jp, "why", w, "");
  return p;
}

IterationRecord readIteration(const Reader& r, const json& ji, const std::string& w) {
  IterationRecord it;
  const double index = r.number(ji, "index", w);
  if (!(index >= 0 && index <= 9999) || index != std::floor(index))
    r.fail(w + ".index", "is not an iteration number (0-9999)");
  it.index = static_cast<int>(index);
  it.cloud_points = r.count<std::size_t>(ji, "cloud_points", w, 0);
  it.cloud_mass = r.number(ji, "cloud_mass", w, 0.0);
  it.candidates = r.count<std::size_t>(ji, "candidates", w, 0);
  if (const json* rej = r.optional(ji, "rejected")) {
    if (!rej->is_array()) r.fail(w + ".rejected", "is not a list of reasons");
    for (std::size_t k = 0; k < rej->size(); ++k) {
      if (!(*rej)[k].is_string())
        r.fail(w + ".rejected[" + std::to_string(k) + "]", "is not a string");
      it.rejected.push_back((*rej)[k].get<std::string>());
    }
  }
  it.times = readTimes(r, ji, "times", w);
  if (const json* rank = r.optional(ji, "ranking")) {
    if (!rank->is_array()) r.fail(w + ".ranking", "is not a list");
    for (std::size_t k = 0; k < rank->size(); ++k)
      it.ranking.push_back(readCandidate(r, (*rank)[k], w + ".ranking[" + std::to_string(k) + "]"));
  }
  if (r.optional(ji, "candidate")) {
    it.has_candidate = true;
    it.candidate = readCandidate(r, ji["candidate"], w + ".candidate");
    const json& st = r.field(ji, "stability", w);
    it.stability.finger[0] = readFinger(r, st, "left", w + ".stability");
    it.stability.finger[1] = readFinger(r, st, "right", w + ".stability");
  }
  const json& ps = r.field(ji, "probes", w);
  if (!ps.is_array()) r.fail(w + ".probes", "is not a list");
  for (std::size_t k = 0; k < ps.size(); ++k)
    it.probes.push_back(readProbe(r, ps[k], w + ".probes[" + std::to_string(k) + "]"));
  return it;
}

}  // namespace

bool parseOutcome(const std::string& name, TrialOutcome* out) {
  for (TrialOutcome o :
       {TrialOutcome::grasped, TrialOutcome::failed_grasp, TrialOutcome::object_disturbed,
        TrialOutcome::no_stable_grasp, TrialOutcome::no_reachable_probe, TrialOutcome::fault})
    if (name == toString(o)) return *out = o, true;
  return false;
}

std::string trialToJson(const TrialResult& r, int indent) {
  json j;
  j["seed"] = r.seed;
  j["outcome"] = toString(r.outcome);
  j["reason"] = r.reason;
  j["probes"] = r.probes;
  j["grasp_executed"] = r.grasp_executed;
  j["grasp"] = {
      {"success", r.grasp.success}, {"disturbed", r.grasp.disturbed}, {"reason", r.grasp.reason}};
  // Written only when the hardware judged more than one way, so older records read the same.
  if (!r.grasp.verdicts.empty()) {
    json vs = json::array();
    for (const JudgeVerdict& v : r.grasp.verdicts) {
      json numbers = json::object();
      for (const auto& [name, value] : v.numbers) numbers[name] = value;
      vs.push_back(
          {{"judge", v.judge}, {"success", v.success}, {"reason", v.reason}, {"numbers", numbers}});
    }
    j["grasp"]["verdicts"] = vs;
  }
  j["disturbances"] = r.disturbances;
  j["frame_returns"] = r.frame_returns;
  j["cells_after_depth"] = r.cells_after_depth;
  j["cells_after_priors"] = r.cells_after_priors;
  j["setup_times"] = toJson(r.setup_times);
  j["elapsed_s"] = r.elapsed_s;
  j["iterations"] = json::array();
  for (const auto& it : r.iterations) j["iterations"].push_back(toJson(it));
  // Invalid UTF-8 in a plugin's message must not make the record unwritable.
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

TrialResult trialFromJson(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(source + ": not valid JSON (" + e.what() + ")");
  }
  const Reader r(source);
  TrialResult t;
  const json& seed = r.field(j, "seed", "");
  if (!seed.is_number_unsigned()) r.fail("seed", "is not a non-negative integer");
  t.seed = seed.get<std::uint64_t>();
  const std::string outcome = r.text(j, "outcome", "");
  if (!parseOutcome(outcome, &t.outcome))
    r.fail("outcome", "'" + outcome + "' is not an outcome (grasped, failed_grasp, ...)");
  t.reason = r.text(j, "reason", "", "");
  t.probes = r.count<int>(j, "probes", "", 0);
  t.grasp_executed = r.boolean(j, "grasp_executed", "", false);
  if (const json* g = r.optional(j, "grasp")) {
    t.grasp.success = r.boolean(*g, "success", "grasp", false);
    t.grasp.disturbed = r.boolean(*g, "disturbed", "grasp", false);
    t.grasp.reason = r.text(*g, "reason", "grasp", "");
    if (const json* vs = r.optional(*g, "verdicts")) {
      if (!vs->is_array()) r.fail("grasp.verdicts", "is not a list");
      for (std::size_t i = 0; i < vs->size(); ++i) {
        const std::string w = "grasp.verdicts[" + std::to_string(i) + "]";
        const json& v = (*vs)[i];
        JudgeVerdict out;
        out.judge = r.text(v, "judge", w);
        out.success = r.boolean(v, "success", w, false);
        out.reason = r.text(v, "reason", w, "");
        if (const json* n = r.optional(v, "numbers")) {
          if (!n->is_object()) r.fail(w + ".numbers", "is not a map of names to numbers");
          for (const auto& [name, value] : n->items())
            out.numbers.emplace_back(name, r.number(*n, name.c_str(), w + ".numbers", 0.0));
        }
        t.grasp.verdicts.push_back(std::move(out));
      }
    }
  }
  t.disturbances = r.count<int>(j, "disturbances", "", 0);
  t.frame_returns = r.count<std::size_t>(j, "frame_returns", "", 0);
  t.cells_after_depth = r.count<std::size_t>(j, "cells_after_depth", "", 0);
  t.cells_after_priors = r.count<std::size_t>(j, "cells_after_priors", "", 0);
  t.setup_times = readTimes(r, j, "setup_times", "");
  t.elapsed_s = r.number(j, "elapsed_s", "", 0.0);
  const json& its = r.field(j, "iterations", "");
  if (!its.is_array()) r.fail("iterations", "is not a list");
  for (std::size_t i = 0; i < its.size(); ++i)
    t.iterations.push_back(readIteration(r, its[i], "iterations[" + std::to_string(i) + "]"));
  return t;
}

void writeTrialJson(const TrialResult& result, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot write the trial record");
  out << trialToJson(result) << "\n";
  if (!out) throw Error(path + ": cannot write the trial record (disk full?)");
}

TrialResult readTrialJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the trial record");
  std::ostringstream s;
  s << in.rdbuf();
  return trialFromJson(s.str(), path);
}

}  // namespace pretouch
