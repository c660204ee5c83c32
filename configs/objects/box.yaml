# An opaque cardboard box (a tea box), 6 x 8 x 12 cm.
name: box
# Solid in the model, a box of tea bags is mostly air: 0.14 kg over its 0.58 l (cardboard's own
# density, 700 kg/m3, is the default for a solid of it).
materials:
  cardboard: {relative_permittivity: 2.0, density_kg_m3: 250}
parts:
  - type: box
    size_m: [0.06, 0.08, 0.12]
    material: cardboard
