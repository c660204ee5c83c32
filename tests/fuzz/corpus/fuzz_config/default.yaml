# The paper's configuration (Jiang & Smith, Section VII). Presets include this file and override
# what they change; `pretouch validate FILE` checks any of them.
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


stability:
  name: knn_mean
  params:
    k: 40

loop:
  max_iterations: 10
  max_probes: 10
  time_budget_s: 600
  stability_threshold: 0.7
  best_effort_grasp: false
  probe_backoff_m: 0.05
  probe_overshoot_m: 0.02
