# The paper's Table I (Jiang & Smith, Section VII): the default configuration on the coffee press
# and the juice bottle, and the same with the paper's own planner (weighted PCA), with the
# published row beside each measured one.
#   pretouch bench configs/experiments/table1.yaml [--trials 50] [--jobs 2]
name: table1
seed: 1
scenes:
  - file: ../scenes/coffee_press.yaml
    trials: 12
    reference: {source: "Jiang & Smith, Table I", trials: 12, successes: 12, probes_per_grasp: 1.54}
  - file: ../scenes/juice_bottle.yaml
    trials: 10
    reference: {source: "Jiang & Smith, Table I", trials: 10, successes: 9, probes_per_grasp: 0.40}
variants:
  - name: pretouch
    config: ../default.yaml
  - name: paper_planner
    config: ../presets/weighted_pca.yaml
