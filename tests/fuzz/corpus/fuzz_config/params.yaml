include: [a.yaml]
stability:
  name: knn_mean
  params: {k: 40, max_distance_m: .inf, query: contact, list: [1, 2, 3]}
priors:
  - {name: occlusion, params: {decay_per_m: 4.0}}
experiment:
  name: t
  scenes: [s.yaml]
  trials_per_scene: 3
  variants:
    - {name: a, overrides: {loop: {max_probes: 2}}}
