# A real mesh (configs/objects/real/sh3d_coffee_press.yaml) on the table in front of a PR2, placed
# as configs/scenes/coffee_press.yaml places the shipped press. World frame: the robot base on
# the floor, x forward, y left, z up. A trial samples the object's pose: nominal pose plus
# offsets drawn uniformly from the sample ranges (seeded by this seed and the trial's seed).
name: sh3d_coffee_press
seed: 11
table:
  height_m: 0.75                # table top, world z
  min_xy_m: [0.35, -0.60]       # extent of the top, world x-y
  max_xy_m: [1.15, 0.60]
camera:                         # the PR2 head Kinect, about 1.4 m up, 0.6 m behind the object
  position_m: [0.08, 0.0, 1.40]
  look_at_m: [0.68, 0.0, 0.82]
objects:
  - model: ../../objects/real/sh3d_coffee_press.yaml
    pose: {x_m: 0.68, y_m: 0.0, yaw_rad: 0.0}
    sample: {x_m: [-0.03, 0.03], y_m: [-0.05, 0.05], yaw_rad: [-3.14159, 3.14159]}
