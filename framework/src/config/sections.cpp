#include "pretouch/config/sections.hpp"

namespace pretouch {

void bindTopLevel(ParamBinder& b, Config& c) {
  b.integer("seed", c.seed, 0, 9.0e15,
            "The trial's random seed (sensor noise, sampling); `--seed` overrides it");
}

void bindMap(ParamBinder& b, OccupancyMapParams& m) {
  b.real("resolution_m", m.resolution_m, "m", 0.001, 0.1, "Edge of an occupancy cell (OctoMap)");
  b.real("p_hit", m.p_hit, "", 0.5, 1.0,
         "Occupancy after one depth return in a cell (the beam model); strictly inside (0.5, 1)");
  b.real("p_miss", m.p_miss, "", 0.0, 0.5,
         "Occupancy after one ray passes through a cell; strictly inside (0, 0.5)");
  b.real("clamp_min", m.clamp_min, "", 0.0, 0.5, "No cell's occupancy falls below this");
  b.real("clamp_max", m.clamp_max, "", 0.5, 1.0, "No cell's occupancy rises above this");
}

void bindWorkspace(ParamBinder& b, Box& workspace) {
  b.realArray("min_m", workspace.min_m, "m", "Lowest corner of the box, world frame");
  b.realArray("max_m", workspace.max_m, "m", "Highest corner of the box, world frame");
}

void bindGripper(ParamBinder& b, GripperModel& g) {
  b.realArray("palm_min_m", g.palm.min_m, "m", "Palm box's lowest corner, tool frame");
  b.realArray("palm_max_m", g.palm.max_m, "m", "Palm box's highest corner, tool frame");
  b.real("finger_start_x_m", g.finger_start_x_m, "m", 0.0, 1.0,
         "Where the fingers leave the palm, along the approach (x)");
  b.real("finger_end_x_m", g.finger_end_x_m, "m", 0.0, 1.0, "The fingertips, along x");
  b.real("finger_thickness_m", g.finger_thickness_m, "m", 0.001, 0.2,
         "A finger's thickness along y, outward from its pad");
  b.real("finger_height_m", g.finger_height_m, "m", 0.001, 0.2, "A finger's height along z");
  b.real("fingertip_radius_m", g.fingertip_radius_m, "m", 0.0, 0.1,
         "Radius of the rounded fingertip's end, seen facing the pad (0: square)");
  b.real("pad_centre_x_m", g.pad_centre_x_m, "m", 0.0, 1.0,
         "Pad centre along the finger (the stability metric's query point)");
  b.real("pad_length_m", g.pad_length_m, "m", 0.001, 0.2, "Pad size along x");
  b.real("pad_height_m", g.pad_height_m, "m", 0.001, 0.2, "Pad size along z");
  b.real("min_opening_m", g.min_opening_m, "m", 0.0, 0.5, "Narrowest gap between the pads");
  b.real("max_opening_m", g.max_opening_m, "m", 0.001, 0.5, "Widest gap between the pads");
  b.real("tool_point_x_m", g.tool_point_x_m, "m", 0.0, 1.0,
         "The grasp point along x (the fingers' tool frame origin)");
  b.real("pregrasp_backoff_m", g.pregrasp_backoff_m, "m", 0.0, 1.0,
         "The pregrasp pose stands this far back along the approach");
}

void bindLoop(ParamBinder& b, LoopConfig& l) {
  b.integer("max_iterations", l.max_iterations, 1, 1000, "Planning rounds before giving up");
  b.integer("max_probes", l.max_probes, 0, 1000, "Pretouch probes in a trial at the most");
  b.real("time_budget_s", l.time_budget_s, "s", 0.0, 86400.0, "Wall time a trial may take");
  b.real("stability_threshold", l.stability_threshold, "", 0.0, 1.0,
         "A candidate is grasped when its stability reaches this (s_t of the paper)");
  b.boolean("best_effort_grasp", l.best_effort_grasp,
            "At the bounds, grasp the best candidate anyway");
  b.real("probe_backoff_m", l.probe_backoff_m, "m", 0.0, 0.5,
         "The pretouch pose stands this far from the contact area");
  b.real("probe_overshoot_m", l.probe_overshoot_m, "m", 0.0, 0.2,
         "A probe travels this far past the contact area");
  b.real("probe_speed_m_per_s", l.probe_speed_m_per_s, "m/s", 1e-4, 1.0,
         "Probe speed (0.0047: about 0.2 mm per sensor update at 23 Hz)");
  b.real("probe_obstacle_min_p", l.probe_obstacle_min_p, "", 0.01, 0.99,
         "While a probe travels, only cells at or above this block it (sensed ones)");
  b.real("probe_face_min_p", l.probe_face_min_p, "", 0.5, 0.99,
         "Hypothesised cells at or above this under the fingertip's face, off the sensor's axis, "
         "stop a probe");
  b.choice("probe_target", l.probe_target,
           {{"first_touch", LoopConfig::ProbeTarget::first_touch},
            {"contact", LoopConfig::ProbeTarget::contact},
            {"knn_centroid", LoopConfig::ProbeTarget::knn_centroid}},
           "Where a probe aims: where the closing finger first meets the cloud, the cell the pad "
           "is expected to meet first, or the centroid of the cells the metric weighed");
  b.real("probe_sensed_allowance_m", l.probe_sensed_allowance_m, "m", 0.0, 0.05,
         "How far past a sensed cell on the sensor's axis a probe may go on (depth noise)");
  b.integer("max_candidates", l.max_candidates, 1, 100,
            "Candidates tried per iteration when one is unreachable");
  b.integer("depth_frames", l.depth_frames, 1, 300,
            "Depth frames integrated before the priors (the Kinect gives 30 per second)");
}

std::vector<FrameworkSection> frameworkSections() {
  const Config c;
  return {
      {"",
       "Keys at the top of a config file. Beside `seed`: `include` (a file, or a list, merged "
       "under this one), `plugin_dirs` (directories to load plugins from; only trusted ones are "
       "used), one section per "
       "plugin role (`hardware`, `depth_sensor`, `planner`, `stability`, `pretouch_sensor`, "
       "`motion`: `{name, params}` or just the name) and `priors` (a list of such sections, "
       "applied in order); their parameters are below.",
       sectionSchema(bindTopLevel, c)},
      {"map", "The occupancy map (OctoMap's sensor model and clamping).",
       sectionSchema(bindMap, c.map)},
      {"workspace",
       "The box, world frame, that depth rays and the priors are cropped to; `min_m` may not "
       "exceed `max_m` and the box must have a volume. Without the section nothing is cropped.",
       sectionSchema(bindWorkspace, c.workspace)},
      {"gripper",
       "The parallel-jaw gripper in its tool frame (x the approach, y the closing axis); the "
       "defaults are the PR2's. `finger_end_x_m` must exceed `finger_start_x_m` and "
       "`max_opening_m` `min_opening_m`.",
       sectionSchema(bindGripper, c.gripper)},
      {"loop", "The bounds of the grasp loop (Algorithm 1) and how it probes.",
       sectionSchema(bindLoop, c.loop)},
  };
}

}  // namespace pretouch
