# An opaque ceramic mug without its handle: a cylinder 8 cm across and 9.5 cm tall.
name: mug
materials:
  ceramic: {relative_permittivity: 6.0}
parts:
  - type: cylinder
    radius_m: 0.040
    height_m: 0.095
    segments: 64
    material: ceramic
