# The clear tumbler on the table in front of a PR2: all glass, so the head Kinect returns nothing
# from it, only a shadow on the table behind it. World frame: the robot base on the floor, x
# forward, y left, z up. A trial samples the object's pose: nominal pose plus offsets drawn
# uniformly from the sample ranges (seeded by this seed and the trial's seed).
name: clear_tumbler
seed: 15
table:
  height_m: 0.75                # table top, world z
  min_xy_m: [0.35, -0.60]       # extent of the top, world x-y
  max_xy_m: [1.15, 0.60]
camera:                         # the PR2 head Kinect, about 1.4 m up, 0.6 m behind the object
  position_m: [0.08, 0.0, 1.40]
  look_at_m: [0.68, 0.0, 0.82]
objects:
  - model: ../objects/clear_tumbler.yaml
    pose: {x_m: 0.68, y_m: 0.0, yaw_rad: 0.0}
    sample: {x_m: [-0.03, 0.03], y_m: [-0.05, 0.05], yaw_rad: [-3.14159, 3.14159]}
