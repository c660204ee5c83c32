# The paper's setup (coffee press scene, Kinect, priors, weighted PCA planner) with the infrared
# proximity sensor in place of the seashell one. From this folder of a source checkout:
#   pretouch run optical_proximity.yaml --plugin-dir build/plugins
# The build writes build/optical_proximity.yaml, the same with `include:` pointing at the
# installed configs.
include: ../../../configs/default.yaml

pretouch_sensor:
  name: optical_proximity
  params:
    threshold: 0.02            # a plastic or painted surface at about 2 cm
    glass_reflectance: 0.04    # Fresnel reflection: glass is seen within about 2 mm
    window_readings: 4
