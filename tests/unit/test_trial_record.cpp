// The trial record: what `run --record` writes, `bench` stores and `plot` reads back.
#include <gtest/gtest.h>

#include <regex>

#include "pretouch/engine/trial_record.hpp"

using namespace pretouch;

namespace {

Pose poseAt(double x, double y, double z, double yaw_rad) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  p.translation() = Vec3(x, y, z);
  return p;
}

TrialResult sampleTrial() {
  TrialResult r;
  r.seed = 18446744073709551615ULL;  // the largest seed survives JSON
  r.outcome = TrialOutcome::no_reachable_probe;
  r.reason = "a reason with \"quotes\" and a newline\n";
  r.probes = 2;
  r.grasp_executed = true;
  r.grasp.success = false;
  r.grasp.disturbed = true;
  r.grasp.reason = "the palm met the knob";
  r.disturbances = 1;
  r.frame_returns = 291000;
  r.cells_after_depth = 1234, r.cells_after_priors = 5678;
  r.setup_times.capture_s = 0.1, r.setup_times.priors_s = 1.0 / 3.0;
  r.elapsed_s = 2.5;
  IterationRecord it;
  it.index = 1;
  it.cloud_points = 42, it.cloud_mass = 30.125, it.candidates = 7;
  it.rejected = {"#1 side: approach blocked"};
  it.has_candidate = true;
  it.candidate.family = "side";
  it.candidate.score = 0.1 + 0.2;  // not exactly representable in decimal
  it.candidate.opening_m = 0.0835;
  it.candidate.world_T_tool = poseAt(0.6, 0.01, 0.85, 0.7);
  it.candidate.world_T_pregrasp = poseAt(0.5, 0.01, 0.85, 0.7);
  it.candidate.approach_dir = Vec3(1, 0, 0);
  it.candidate.closing_axis = Vec3(0, 1, 0);
  it.candidate.contacts_world = {Vec3(0.6, 0.04, 0.85), Vec3(0.6, -0.04, 0.85)};
  it.ranking = {it.candidate};
  it.stability.finger[0] = {0.65, Vec3(0.6, 0.04, 0.85), 40};
  it.stability.finger[1] = {0.9, Vec3(0.6, -0.04, 0.85), 38};
  it.times.plan_s = 0.02;
  ProbeRecord p;
  p.finger = Finger::right;
  p.motion.finger = Finger::right;
  p.motion.world_T_sensor_start = poseAt(0.55, -0.1, 0.86, -1.2);
  p.motion.direction = Vec3(0, 1, 0);
  p.motion.travel_m = 0.07, p.motion.opening_m = 0.01, p.motion.target_m = Vec3(0.6, -0.04, 0.86);
  p.result.completed = true, p.result.detected = true, p.result.travelled_m = 0.046;
  p.result.detection_point_m = Vec3(0.6, -0.044, 0.86);
  p.result.readings = 210, p.measurements = 200, p.nearest_estimate_m = 0.003;
  p.cells_updated = 17;
  p.why = "the weakest contact of the best candidate";
  ProbeRecord skipped;
  skipped.skipped = "probe travel blocked after 3.0 of 50.0 mm";
  it.probes = {p, skipped};
  r.iterations = {it};
  return r;
}

/// The record's text without its rotations, which pass through a unit quaternion (the last bit
/// of a rotation matrix does not survive that).
std::string withoutRotations(const std::string& json) {
  return std::regex_replace(json, std::regex(R"("orientation_xyzw": \[[^\]]*\])"), "ROT");
}

}  // namespace

TEST(TrialRecord, WriteReadWriteGivesTheSameRecord) {
  const TrialResult r = sampleTrial();
  const std::string once = trialToJson(r);
  const TrialResult back = trialFromJson(once, "test");
  const std::string twice = trialToJson(back);
  EXPECT_TRUE(withoutRotations(twice) == withoutRotations(once))
      << "the texts differ beyond rotations";
  EXPECT_NE(withoutRotations(once).find("ROT"), std::string::npos);
  EXPECT_EQ(back.seed, r.seed);
  EXPECT_EQ(back.outcome, r.outcome);
  EXPECT_EQ(back.reason, r.reason);
  EXPECT_EQ(back.iterations.at(0).candidate.score, r.iterations[0].candidate.score);  // bit equal
  EXPECT_EQ(back.setup_times.priors_s, r.setup_times.priors_s);
  const auto& q = back.iterations[0].probes.at(0);
  EXPECT_EQ(q.finger, Finger::right);
  EXPECT_EQ(q.why, r.iterations[0].probes[0].why);
  EXPECT_EQ(q.result.detection_point_m, r.iterations[0].probes[0].result.detection_point_m);
  EXPECT_TRUE(q.motion.world_T_sensor_start.isApprox(
      r.iterations[0].probes[0].motion.world_T_sensor_start, 1e-12));
  EXPECT_EQ(back.iterations[0].probes.at(1).skipped, "probe travel blocked after 3.0 of 50.0 mm");
  EXPECT_EQ(back.iterations[0].stability.finger[1].support_points, 38u);
  EXPECT_EQ(back.iterations[0].ranking.size(), 1u);
}

TEST(TrialRecord, OneLineAndIndentedAreTheSameRecord) {
  const TrialResult r = sampleTrial();
  const std::string line = trialToJson(r, -1);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_TRUE(withoutRotations(trialToJson(trialFromJson(line, "line"))) ==
              withoutRotations(trialToJson(r)));
}

TEST(TrialRecord, BadRecordsNameWhatIsWrong) {
  auto message = [](const std::string& text) {
    try {
      trialFromJson(text, "t.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("{").find("t.json: not valid JSON"), std::string::npos);
  EXPECT_NE(message("[]").find("t.json: the record is not an object"), std::string::npos)
      << message("[]");
  EXPECT_NE(message(R"({"seed": -1, "outcome": "grasped", "iterations": []})")
                .find("seed is not a non-negative integer"),
            std::string::npos);
  EXPECT_NE(message(R"({"seed": 1, "outcome": "won", "iterations": []})")
                .find("outcome 'won' is not an outcome"),
            std::string::npos);
  std::string bad = trialToJson(sampleTrial(), -1);
  const std::string rot = "\"orientation_xyzw\":[0.0,";  // yaw only: x = 0
  ASSERT_NE(bad.find(rot), std::string::npos);
  bad.replace(bad.find(rot), rot.size(), "\"orientation_xyzw\":[9.0,");
  EXPECT_NE(message(bad).find("iterations[0].candidate.grasp.orientation_xyzw is not a unit"),
            std::string::npos)
      << message(bad);
  EXPECT_EQ(message(R"({"seed": 4, "outcome": "fault", "iterations": []})"), "accepted");
}

TEST(TrialRecord, EveryOutcomeHasAName) {
  for (TrialOutcome o :
       {TrialOutcome::grasped, TrialOutcome::failed_grasp, TrialOutcome::object_disturbed,
        TrialOutcome::no_stable_grasp, TrialOutcome::no_reachable_probe, TrialOutcome::fault}) {
    TrialOutcome back = TrialOutcome::grasped;
    ASSERT_TRUE(parseOutcome(toString(o), &back));
    EXPECT_EQ(back, o);
  }
  TrialOutcome x;
  EXPECT_FALSE(parseOutcome("unknown", &x));
}

TEST(TrialRecord, EveryJudgesVerdictRoundTripsAndOlderRecordsHaveNone) {
  TrialResult r = sampleTrial();
  const TrialResult plain = trialFromJson(trialToJson(r), "test");
  EXPECT_TRUE(plain.grasp.verdicts.empty());
  EXPECT_EQ(trialToJson(r).find("verdicts"), std::string::npos);
  r.grasp.verdicts = {
      {"geometric", true, "both pads in contact", {}},
      {"physics", false, "the box slipped", {{"slip_mm", 12.25}, {"tilt_deg", 0.1}}}};
  const TrialResult back = trialFromJson(trialToJson(r), "test");
  ASSERT_EQ(back.grasp.verdicts.size(), 2u);
  EXPECT_EQ(back.grasp.verdicts[0].judge, "geometric");
  EXPECT_TRUE(back.grasp.verdicts[0].success);
  EXPECT_EQ(back.grasp.verdicts[1].reason, "the box slipped");
  EXPECT_FALSE(back.grasp.verdicts[1].success);
  ASSERT_EQ(back.grasp.verdicts[1].numbers.size(), 2u);
  EXPECT_EQ(back.grasp.verdicts[1].numbers[0].first, "slip_mm");
  EXPECT_EQ(back.grasp.verdicts[1].numbers[0].second, 12.25);
  // A verdict with a number that is not one names where.
  std::string text = trialToJson(r);
  const auto at = text.find("12.25");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 5, "\"x\"");
  try {
    trialFromJson(text, "t.json");
    ADD_FAILURE() << "accepted a non-number";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("grasp.verdicts[1].numbers"), std::string::npos)
        << e.what();
  }
}
