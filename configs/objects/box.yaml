# An opaque cardboard box (a tea box), 6 x 8 x 12 cm.
name: box
materials:
  cardboard: {relative_permittivity: 2.0}
parts:
  - type: box
    size_m: [0.06, 0.08, 0.12]
    material: cardboard
