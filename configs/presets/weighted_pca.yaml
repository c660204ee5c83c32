# The paper's grasp planner: Hsiao et al.'s cluster bounding box with each cell weighted by its
# occupancy probability (Jiang & Smith, Section V), on the default's priors, sensors and loop.
include: ../default.yaml

planner:
  name: weighted_pca
