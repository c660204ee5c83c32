#include "ompl_fcl.hpp"

#include <cmath>
#include <cstdio>
#include <functional>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/kpiece/LBKPIECE1.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/sbl/SBL.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "pretouch/core/clock.hpp"
#include "pretouch/core/error.hpp"

namespace pretouch::plugins {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

constexpr double kPi = 3.14159265358979323846;

const std::vector<std::string>& plannerNames() {
  static const std::vector<std::string> names = {"rrt_connect", "rrt",    "rrt_star", "prm",
                                                 "lazy_prm",    "kpiece", "bkpiece",  "lbkpiece",
                                                 "est",         "bi_est", "sbl"};
  return names;
}

ob::PlannerPtr makePlanner(const std::string& name, const ob::SpaceInformationPtr& si) {
  if (name == "rrt_connect") return std::make_shared<og::RRTConnect>(si);
  if (name == "rrt") return std::make_shared<og::RRT>(si);
  if (name == "rrt_star") return std::make_shared<og::RRTstar>(si);
  if (name == "prm") return std::make_shared<og::PRM>(si);
  if (name == "lazy_prm") return std::make_shared<og::LazyPRM>(si);
  if (name == "kpiece") return std::make_shared<og::KPIECE1>(si);
  if (name == "bkpiece") return std::make_shared<og::BKPIECE1>(si);
  if (name == "lbkpiece") return std::make_shared<og::LBKPIECE1>(si);
  if (name == "est") return std::make_shared<og::EST>(si);
  if (name == "bi_est") return std::make_shared<og::BiEST>(si);
  if (name == "sbl") return std::make_shared<og::SBL>(si);
  throw Error("ompl_fcl: unknown planner '" + name + "'.");
}

ompl::msg::LogLevel logLevel(const std::string& name) {
  if (name == "none") return ompl::msg::LOG_NONE;
  if (name == "error") return ompl::msg::LOG_ERROR;
  if (name == "info") return ompl::msg::LOG_INFO;
  if (name == "debug") return ompl::msg::LOG_DEBUG;
  return ompl::msg::LOG_WARN;
}

/// Restarts OMPL's process-wide seed sequence. OMPL reports an error when seeds were already
/// handed out (its warning that earlier generators stay as they were); that is expected here,
/// because every generator the next plan uses is created after this call.
void reseedOmpl(std::uint32_t seed) {
  if (seed == 0) return;
  const auto level = ompl::msg::getLogLevel();
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed);
  ompl::msg::setLogLevel(level);
}

Pose toPose(const ob::State* state) {
  const auto* s = state->as<ob::SE3StateSpace::StateType>();
  const auto& r = s->rotation();
  Pose p = Pose::Identity();
  p.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  p.translation() = Vec3(s->getX(), s->getY(), s->getZ());
  return p;
}

void fromPose(const Pose& p, ob::State* state) {
  auto* s = state->as<ob::SE3StateSpace::StateType>();
  s->setXYZ(p.translation().x(), p.translation().y(), p.translation().z());
  const Eigen::Quaterniond q = Eigen::Quaterniond(p.linear()).normalized();
  s->rotation().x = q.x();
  s->rotation().y = q.y();
  s->rotation().z = q.z();
  s->rotation().w = q.w();
}

/// OMPL's motion check = the plugin's own straight-segment check, so a path OMPL accepts passes
/// segmentFree pose for pose. Both ends are checked: shortcutting starts motions at interpolated
/// states that no one has checked yet.
class SegmentValidator final : public ob::MotionValidator {
 public:
  SegmentValidator(ob::SpaceInformation* si, CollisionScene* scene, double opening_m)
      : ob::MotionValidator(si), scene_(scene), opening_m_(opening_m) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok =
        scene_
            ->checkSegment(toPose(s1), toPose(s2), opening_m_, true, CollisionScene::Order::bisect)
            .free;
    (ok ? valid_ : invalid_)++;
    return ok;
  }

  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Pose a = toPose(s1), b = toPose(s2);
    const SegmentCheck c = scene_->checkSegment(a, b, opening_m_, true);
    if (!c.free) {
      last_valid.second = c.last_free_fraction;
      if (last_valid.first != nullptr)
        fromPose(interpolatePose(a, b, c.last_free_fraction), last_valid.first);
      ++invalid_;
      return false;
    }
    ++valid_;
    return true;
  }

 private:
  CollisionScene* scene_;
  double opening_m_;
};

void requireFinite(const Pose& p, const char* what) {
  if (!p.matrix().allFinite())
    throw Error(std::string("ompl_fcl: the ") + what +
                " pose is not finite; pass a valid world-frame tool pose.");
}

}  // namespace

void OmplFclMotionChecker::Settings::bind(ParamBinder& b) {
  b.string("planner", planner, plannerNames(), "OMPL geometric planner in SE(3)");
  b.real("time_limit_s", time_limit_s, "s", 0.001, 600.0, "Planning time limit of one planPath");
  b.real("bounds_margin_m", bounds_margin_m, "m", 0.01, 10.0,
         "The sampled box is the box around start and goal positions grown by this");
  b.boolean("simplify", simplify,
            "Shortcut and prune the found path (vertex reduction, shortcutting)");
  b.boolean("try_straight_first", try_straight_first,
            "Return the straight segment when it is free, without planning");
  b.real("rotation_weight_m", rotation_weight_m, "m", 0.001, 10.0,
         "Metres per radian of OMPL's SO(3) distance (half the turn) in SE(3); 0.37 = 2 x "
         "fingertip reach");
  b.real("step_m", step_m, "m", 1e-5, 0.1,
         "Translation between checked poses along a straight segment");
  b.real("step_deg", step_deg, "deg", 0.01, 45.0,
         "Rotation between checked poses along a straight segment");
  b.real("obstacle_min_p", obstacle_min_p, "", 0.01, 0.99,
         "Map cells with occupancy above this are obstacles (0.5 avoids hypothesised prior "
         "cells too)");
  b.real("palm_inset_m", palm_inset_m, "m", 0.0, 0.05,
         "The palm may reach this far into obstacle cells fainter than palm_firm_min_p (at "
         "least the planner's hypothesis_inset_m, which grants it to a side grasp's palm under "
         "a firm cell only); 0: every obstacle cell stops the palm at its face");
  b.real("palm_firm_min_p", palm_firm_min_p, "", 0.01, 1.0,
         "Obstacle cells at least this sure stop the palm at their face (the planner's "
         "firm_min_p)");
  b.boolean("palm_outside_pads_inset", palm_outside_pads_inset,
            "The palm above and below the fingers' height may reach palm_inset_m into every "
            "obstacle cell, firm ones too (the planner's palm_outside_pads_inset)");
  b.real("table_thickness_m", table_thickness_m, "m", 0.001, 2.0,
         "Thickness of the table box below the table plane");
  b.real("table_default_extent_m", table_default_extent_m, "m", 0.01, 100.0,
         "Table box size along an axis whose extent the segmentation does not give");
  b.real("clearance_m", clearance_m, "m", 0.0, 0.1, "Every gripper box grows by this on each side");
  b.integer("seed", seed, 0, 4294967295.0,
            "Seed of OMPL's random generators (0: OMPL's clock-based seed)");
  b.string("log_level", log_level, {"none", "error", "warn", "info", "debug"},
           "OMPL's console output level");
}

CollisionSceneOptions OmplFclMotionChecker::Settings::sceneOptions() const {
  CollisionSceneOptions o;
  o.obstacle_min_p = obstacle_min_p;
  o.palm_inset_m = palm_inset_m;
  o.palm_firm_min_p = palm_firm_min_p;
  o.palm_outside_pads_inset = palm_outside_pads_inset;
  o.table_thickness_m = table_thickness_m;
  o.table_default_extent_m = table_default_extent_m;
  o.clearance_m = clearance_m;
  o.step_m = step_m;
  o.step_rad = step_deg * kPi / 180.0;
  return o;
}

ParamSchema OmplFclMotionChecker::schema() {
  return schemaOf<Settings>();
}

OmplFclMotionChecker::OmplFclMotionChecker(const ParamSet& params)
    : settings_(fromParams<Settings>(params)), scene_(settings_.sceneOptions()) {
  ompl::msg::setLogLevel(logLevel(settings_.log_level));
  reseedOmpl(settings_.seed);
}

OmplFclMotionChecker::~OmplFclMotionChecker() = default;

void OmplFclMotionChecker::setEnvironment(const OccupancyMap& map, const TablePlane& table,
                                          const GripperModel& gripper) {
  scene_.setEnvironment(map, table, gripper);
}

double OmplFclMotionChecker::obstacleThreshold() const {
  return scene_.options().obstacle_min_p;
}

void OmplFclMotionChecker::setObstacleThreshold(double min_p) {
  scene_.setObstacleThreshold(min_p);
}

bool OmplFclMotionChecker::segmentFree(const Pose& from, const Pose& to, double opening_m,
                                       std::string* why) {
  if (!scene_.ready()) throw Error("ompl_fcl: call setEnvironment before segmentFree.");
  requireFinite(from, "segment start");
  requireFinite(to, "segment end");
  scene_.checkOpening(opening_m);
  const SegmentCheck c = scene_.checkSegment(from, to, opening_m, true);
  if (c.free) {
    if (why) why->clear();
    return true;
  }
  if (why) {
    const Pose hit =
        c.first_hit == 0 ? from : interpolatePose(from, to, double(c.first_hit) / double(c.steps));
    char buf[64];
    std::snprintf(buf, sizeof buf, " at step %zu of %zu", c.first_hit, c.steps);
    *why = scene_.explain(hit, opening_m) + buf + ", tool at " + describe(hit);
  }
  return false;
}

MotionPlan OmplFclMotionChecker::planPath(const Pose& start, const Pose& goal, double opening_m) {
  const auto t0 = SteadyClock::now();
  if (!scene_.ready()) throw Error("ompl_fcl: call setEnvironment before planPath.");
  requireFinite(start, "start");
  requireFinite(goal, "goal");
  scene_.checkOpening(opening_m);

  MotionPlan plan;
  auto finish = [&](MotionPlan& p) -> MotionPlan& {
    p.planning_time_s = secondsSince(t0);
    return p;
  };
  if (!scene_.poseFree(start, opening_m)) {
    plan.reason = "start pose is in collision: " + scene_.explain(start, opening_m) + ", tool at " +
                  describe(start);
    return finish(plan);
  }
  if (!scene_.poseFree(goal, opening_m)) {
    plan.reason = "goal pose is in collision: " + scene_.explain(goal, opening_m) + ", tool at " +
                  describe(goal);
    return finish(plan);
  }
  if (settings_.try_straight_first && scene_.checkSegment(start, goal, opening_m, true).free) {
    plan.found = true;
    plan.waypoints = {start, goal};
    return finish(plan);
  }

  // Every OMPL object is made here, after the reseed, so the plan depends only on the seed and
  // the query (see the class comment).
  reseedOmpl(settings_.seed);
  auto space = std::make_shared<ob::SE3StateSpace>();
  ob::RealVectorBounds bounds(3);
  const Vec3 lo =
      start.translation().cwiseMin(goal.translation()) - Vec3::Constant(settings_.bounds_margin_m);
  const Vec3 hi =
      start.translation().cwiseMax(goal.translation()) + Vec3::Constant(settings_.bounds_margin_m);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(i, lo[i]);
    bounds.setHigh(i, hi[i]);
  }
  space->setBounds(bounds);
  // SE(3) distance = translation (m) + weight x rotation (OMPL's SO(3) distance, rad, at most
  // pi/2).
  space->setSubspaceWeight(1, settings_.rotation_weight_m);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  CollisionScene* scene = &scene_;
  si->setStateValidityChecker(
      [scene, opening_m](const ob::State* s) { return scene->poseFree(toPose(s), opening_m); });
  si->setMotionValidator(std::make_shared<SegmentValidator>(si.get(), scene, opening_m));
  si->setup();

  ob::ScopedState<ob::SE3StateSpace> s_start(space), s_goal(space);
  fromPose(start, s_start.get());
  fromPose(goal, s_goal.get());
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(s_start, s_goal);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));

  ob::PlannerPtr planner = makePlanner(settings_.planner, si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const std::size_t checks_before = scene_.poseChecks();
  const ob::PlannerStatus status =
      planner->solve(ob::timedPlannerTerminationCondition(settings_.time_limit_s));
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "no collision-free path found by %s within %.3f s (%s, %zu pose checks)",
                  settings_.planner.c_str(), settings_.time_limit_s, status.asString().c_str(),
                  scene_.poseChecks() - checks_before);
    plan.reason = buf;
    return finish(plan);
  }

  og::PathGeometric path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  if (settings_.simplify) {
    // Step-bounded passes rather than the time-bounded simplify(), so the result does not depend
    // on the machine's speed.
    const og::PathGeometric raw = path;
    og::PathSimplifier simplifier(si, pdef->getGoal());
    simplifier.reduceVertices(path);
    simplifier.shortcutPath(path);
    simplifier.reduceVertices(path);
    simplifier.collapseCloseVertices(path);
    if (!path.check()) path = raw;
  }

  plan.waypoints.reserve(path.getStateCount());
  for (std::size_t i = 0; i < path.getStateCount(); ++i)
    plan.waypoints.push_back(toPose(path.getState(i)));
  // The caller's own poses at both ends (the states hold them as quaternions).
  plan.waypoints.front() = start;
  plan.waypoints.back() = goal;
  for (std::size_t i = 0; i + 1 < plan.waypoints.size(); ++i) {
    if (!scene_.checkSegment(plan.waypoints[i], plan.waypoints[i + 1], opening_m, true).free) {
      plan.waypoints.clear();
      plan.reason =
          "the planned path failed its final collision check (segment " + std::to_string(i) + ")";
      return finish(plan);
    }
  }
  plan.found = true;
  return finish(plan);
}

}  // namespace pretouch::plugins
