# Antipodal faces of the cloud's convex hull, scored by the probability mass under each pad.
include: ../default.yaml

planner:
  name: cgal_hull
