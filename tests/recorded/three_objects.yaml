# Three objects side by side on the PR2's table, for `pretouch plan` on a frame with several
# objects (tests/recorded). Fixed poses (no sampling), about 0.2 m apart so the segmentation keeps
# them as three clusters.
name: three_objects
seed: 3
table:
  height_m: 0.75
  min_xy_m: [0.35, -0.60]
  max_xy_m: [1.15, 0.60]
camera:
  position_m: [0.08, 0.0, 1.40]
  look_at_m: [0.68, 0.0, 0.82]
objects:
  - model: ../../configs/objects/juice_bottle.yaml
    pose: {x_m: 0.68, y_m: 0.22, yaw_rad: 0.0}
  - model: ../../configs/objects/press_jug.yaml
    pose: {x_m: 0.68, y_m: 0.0, yaw_rad: 0.5}
  - model: ../../configs/objects/box.yaml
    pose: {x_m: 0.70, y_m: -0.20, yaw_rad: 1.0}
