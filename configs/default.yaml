# The paper's configuration (Jiang & Smith, Section VII) with one change, the grasp planner (the
# paper's is presets/weighted_pca.yaml). Presets include this file and override what they change;
# `pretouch validate FILE` checks any of them.
seed: 1

map:
  resolution_m: 0.005   # OctoMap cell size
  p_hit: 0.7            # Kinect beam model (OctoMap's defaults)
  p_miss: 0.4
  clamp_min: 0.1192
  clamp_max: 0.971

# Rays and priors are cropped to this box around the table (world frame, metres).
workspace:
  min_m: [0.30, -0.40, 0.60]
  max_m: [1.10, 0.40, 1.10]

# The simulated tabletop (the built-in default world); see docs/simulation.md.
hardware:
  name: sim
  params:
    scene: scenes/coffee_press.yaml

depth_sensor:
  name: kinect           # Kinect v1: 640 x 480, fx = fy = 525; Nguyen-Izadi-Lovell noise; no returns from glass


# Side, top and rim grasps checked with the contact model the simulator's judge uses; the paper's
# weighted PCA cluster box is presets/weighted_pca.yaml (docs/architecture.md, "Grasp planners",
# says why this one is the default).
planner:
  name: surface_grasp
  params:
    # Cells the gripper must keep clear of, here and in the motion checker below (the two
    # agree). 0.66 lies between a cell seen once and missed once (0.61, mostly depth noise in
    # front of a surface) with the far tail of the occlusion prior's smear, and one Kinect hit
    # (0.7). Blocking on every cell (0.5) kept the palm 5 - 10 mm off round glass, whose widest
    # point the pads then could not reach (docs/architecture.md has the measurements).
    collision_min_p: 0.66
    # Cells the pad rule and the friction cone are checked on: seen in both depth frames (two
    # Kinect hits: 0.845). A cell seen once (0.7) or a prior's guess beside a seen surface is a
    # hypothesis, which the stability metric weighs and the probes settle (0.69 before: 193 ->
    # 216 grasped of 300 over seeds 1-50, 192 -> 218 over 51-100; docs/architecture.md).
    sensed_min_p: 0.80
    # The palm as near as the cells let it, never backed off: standing off 5 mm more put a
    # round object's widest point beyond the pads, and the fingertips met it first (227 -> 230
    # grasped of 300 over seeds 1-50, 224 -> 232 over 51-100; docs/architecture.md).
    depth_steps: 0
    # A top grasp centred over the part it holds (a cap, a neck), not over the whole cloud,
    # which the occlusion prior's smear behind a seen face pulls aside: the part's axis then
    # stays under the pads (249 -> 250 grasped of 300 over seeds 1-50, 245 -> 251 over 51-100;
    # the real bath bottle 33 -> 36 and 29 -> 35 of 50; docs/architecture.md).
    top_centring: held
    # A side grasp's palm may stand up to a cell's centre (half a 5 mm cell's diagonal) inside
    # a faint cell under a seen one: the transparency prior's column under a lid stands where
    # the lid's rim cells stand, up to a cell wider than the lid, and a palm stopped at its face
    # left a jug's widest point beyond the pads (250 -> 270 grasped of 300 over seeds 1-50,
    # 251 -> 270 over 51-100; docs/architecture.md). The motion checker allows as much.
    hypothesis_inset_m: 0.0035
    # ...and above and below the fingers, into every cell, seen ones too: a grasp just under a
    # lid stood its palm at the face of the lid's rim cells, up to a cell wider than the lid
    # (270 -> 277 over seeds 1-50, 270 -> 281 over 51-100; the coffee press 42 -> 48 and
    # 43 -> 48 of 50). The motion checker allows as much.
    palm_outside_pads_inset: true
    # A sensed flat face's pad rule from the line through its cells' steps: a box's face a few
    # degrees off the fingers is a staircase of cells whose treads tie the fingertip with the
    # pad while the face meets the tip first (277 -> 282 over seeds 1-50, 281 -> 280 over
    # 51-100; the box 44 -> 46, the mug 45 -> 48 of 50; docs/architecture.md).
    flat_face_fit: true

stability:
  name: knn_mean
  params:
    k: 40

motion:
  name: ompl_fcl         # OMPL RRTConnect in SE(3), FCL against the map's octree and the table
  params:
    obstacle_min_p: 0.66 # the planner's collision_min_p
    palm_inset_m: 0.0035 # the planner's hypothesis_inset_m
    palm_outside_pads_inset: true  # and its palm_outside_pads_inset

loop:
  max_iterations: 10
  max_probes: 10
  time_budget_s: 600
  stability_threshold: 0.7
  best_effort_grasp: false
  probe_backoff_m: 0.05
  probe_overshoot_m: 0.02
  probe_obstacle_min_p: 0.69   # during a probe only cells seen at least once block (one Kinect hit = 0.7)
  probe_target: first_touch    # where the closing finger meets the cloud first; contact, knn_centroid
  probe_sensed_allowance_m: 0  # go this far past a sensed cell on the sensor's axis (depth noise)
  depth_frames: 2              # Kinect frames before the priors (66 ms; a surface seen twice: p 0.845 > s_t)

pretouch_sensor:
  name: seashell
# Shape priors, applied in this order after the depth model (Section IV; decay 4.0 /m each; each
# prior's `rule` parameter: set, the paper's, or add_log_odds, the authors' later code).
priors:
  - name: occlusion
  - name: transparency
