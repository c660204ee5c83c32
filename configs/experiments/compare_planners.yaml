# The planners on every shipped scene, paired by seed: the surface grasp planner with the priors
# and the seashell probes (the default), the paper's weighted PCA planner and the CGAL convex-hull
# planner with the same, and the "traditional"
# baseline: an unweighted cluster box on what the camera saw, without priors or probes.
#   pretouch bench configs/experiments/compare_planners.yaml --trials 50
name: compare_planners
seed: 1
trials: 20
scenes:
  - ../scenes/coffee_press.yaml
  - ../scenes/press_jug.yaml
  - ../scenes/juice_bottle.yaml
  - ../scenes/box.yaml
  - ../scenes/mug.yaml
  - ../scenes/clear_tumbler.yaml
variants:
  - name: default
    config: ../default.yaml
  - name: weighted_pca
    config: ../presets/weighted_pca.yaml
  - name: cgal_hull
    config: ../presets/cgal_hull.yaml
  - name: pca_baseline
    config: ../presets/pca_baseline.yaml
    set: ["priors=[]", "pretouch_sensor=null"]
