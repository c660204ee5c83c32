# Two real meshes (docs/simulation.md, the end of "Objects"): the default config and the baseline
# without priors or probes, paired by seed. The meshes come from Debian's sweethome3d-furniture:
# run scripts/real-meshes first (scripts/setup does).
#   pretouch bench configs/experiments/real_meshes.yaml --trials 50
name: real_meshes
seed: 1
trials: 20
scenes:
  - ../scenes/real/sh3d_coffee_press.yaml
  - ../scenes/real/sh3d_bath_bottle.yaml
variants:
  - name: default
    config: ../default.yaml
  - name: pca_baseline
    config: ../presets/pca_baseline.yaml
    set: ["priors=[]", "pretouch_sensor=null"]
