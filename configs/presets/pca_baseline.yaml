# The unweighted cluster bounding-box planner (every cell counts 1, whatever its probability):
# with priors and probes off, the paper's "traditional grasp planning on a deterministic cloud".
include: ../default.yaml

planner:
  name: pca_baseline
