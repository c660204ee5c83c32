# What each part of the pipeline contributes, on the scenes with glass: each prior off, no probes,
# the stability threshold s_t and the metric's k, and the electric-field sensor instead of the
# seashell one, and the planner counting as sensed only cells a sensor saw. Every variant is the
# default config with one change.
#   pretouch bench configs/experiments/ablation.yaml --trials 50
name: ablation
seed: 1
trials: 20
scenes:
  - ../scenes/coffee_press.yaml
  - ../scenes/press_jug.yaml
  - ../scenes/juice_bottle.yaml
variants:
  - name: default
    config: ../default.yaml
  - name: no_occlusion
    config: ../default.yaml
    set: ["priors=[{name: transparency}]"]
  - name: no_transparency
    config: ../default.yaml
    set: ["priors=[{name: occlusion}]"]
  - name: no_probes
    config: ../default.yaml
    set: [loop.max_probes=0]
  - name: s_t_0.6
    config: ../default.yaml
    set: [loop.stability_threshold=0.6]
  - name: s_t_0.8
    config: ../default.yaml
    set: [loop.stability_threshold=0.8]
  - name: k_10
    config: ../default.yaml
    set: [stability.params.k=10]
  - name: efield
    config: ../default.yaml
    set: [pretouch_sensor.name=efield]
  - name: sensed_provenance
    config: ../default.yaml
    set: [planner.params.sensed_cells=provenance]
