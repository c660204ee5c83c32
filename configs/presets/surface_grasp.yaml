# Side, top and rim grasps planned with the simulator judge's contact model: the gripper swept in
# clear of every cell, each finger's first touch on its pad, contact normals (PCL) within the
# friction cone; ranked by friction, pad coverage, pad margin, clearance and height.
# The default's planner, named here so that a comparison can say which it ran.
include: ../default.yaml

planner:
  name: surface_grasp
