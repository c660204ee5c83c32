#pragma once

#include <memory>
#include <string>

#include "collision_scene.hpp"
#include "pretouch/config/params.hpp"
#include "pretouch/plugin/motion_checker.hpp"

namespace pretouch::plugins {

/// Free gripper motions with OMPL (geometric planning in SE(3)) and FCL (the gripper's boxes
/// against FCL's OcTree over the current map, plus the table as a box).
///
/// Determinism: OMPL draws the seed of every random generator it creates from one process-wide
/// seed generator. The plugin sets that generator's seed (`ompl::RNG::setSeed`) at creation and
/// again at the start of every planPath, and planPath creates all of OMPL's objects afresh, so the
/// same seed, environment and query give the same path, whatever ran before. Limits: the seed
/// generator is global to the process (another OMPL user in the same process is reseeded too);
/// a planner stopped by its time limit (rrt_star, prm and others that optimise until the limit)
/// depends on the machine's speed; seed 0 leaves OMPL's clock-based seed alone.
/// Not thread-safe.
class OmplFclMotionChecker final : public MotionChecker {
 public:
  static ParamSchema schema();
  explicit OmplFclMotionChecker(const ParamSet& params);
  ~OmplFclMotionChecker() override;

  void setEnvironment(const OccupancyMap& map, const TablePlane& table,
                      const GripperModel& gripper) override;
  MotionPlan planPath(const Pose& world_T_start, const Pose& world_T_goal,
                      double opening_m) override;
  bool segmentFree(const Pose& world_T_from, const Pose& world_T_to, double opening_m,
                   std::string* why) override;
  double obstacleThreshold() const override;
  void setObstacleThreshold(double min_p) override;

  /// The collision side, for tests and benchmarks.
  CollisionScene& scene() { return scene_; }

 private:
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    std::string planner = "rrt_connect";
    double time_limit_s = 1.0;
    double bounds_margin_m = 0.25;
    bool simplify = true;
    bool try_straight_first = true;
    double rotation_weight_m = 0.37;
    double step_m = 0.002;
    double step_deg = 2.0;
    double obstacle_min_p = 0.5;
    double palm_inset_m = 0.0;
    double palm_firm_min_p = 0.84;
    bool palm_outside_pads_inset = false;
    double table_thickness_m = 0.05;
    double table_default_extent_m = 4.0;
    double clearance_m = 0.0;
    std::uint32_t seed = 1;
    std::string log_level = "warn";
    void bind(ParamBinder& b);
    CollisionSceneOptions sceneOptions() const;
  };
  Settings settings_;
  CollisionScene scene_;
};

}  // namespace pretouch::plugins
