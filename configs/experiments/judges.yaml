# The geometric grasp judge measured against the physics judge (a MuJoCo lift test): the default
# configuration on every shipped scene, each executed grasp judged both ways (the physics verdict
# decides the outcome; `pretouch report` shows the agreement per scene and the grasps where the
# judges differ).
#   pretouch bench configs/experiments/judges.yaml --trials 50 --out out/judges.db
#   pretouch report out/judges.db -o out/judges_report
name: judges
seed: 1
trials: 50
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
    set: ["hardware.params.judge=both"]
