# A clear glass tumbler, about 0.25 l: 70 mm across at the rim, 95 mm tall, all glass, open at the
# top. A 2 mm wall, slightly flared, and a 12 mm bottom. The depth camera sees none of it.
# Object frame: z up, origin at the centre of the footprint.
name: clear_tumbler
materials:
  glass: {transparent: true, relative_permittivity: 6.0}
parts:
  - type: lathe
    segments: 64
    profile:            # the outside up, over the rim, the inside down to the floor
      - {z_m: 0.000, r_m: 0.032, material: glass}  # outside wall, flaring to the rim
      - {z_m: 0.095, r_m: 0.035, material: glass}  # rim
      - {z_m: 0.095, r_m: 0.033, material: glass}  # inside wall
      - {z_m: 0.012, r_m: 0.0304, material: glass} # floor
      - {z_m: 0.012, r_m: 0.000}
