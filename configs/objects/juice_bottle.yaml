# A partially transparent juice bottle (PET, about 0.5 l): an opaque paper label band and an
# opaque cap; the bottom, the shoulders and the neck are clear. The cap is screwed on: a grasp of
# the cap lifts the bottle.
name: juice_bottle
# The model is solid where the bottle is full of juice (about 1,040 kg/m3; PET's own 1,380 is the
# default for a solid of it): about 0.7 kg in all.
materials:
  pet: {transparent: true, relative_permittivity: 3.0, density_kg_m3: 1040}
  label: {relative_permittivity: 2.5, density_kg_m3: 1040}
  cap: {relative_permittivity: 2.3, density_kg_m3: 950}
bodies:
  cap: {detaches: false}    # screwed on
parts:
  - type: lathe
    segments: 64
    profile:
      - {z_m: 0.000, r_m: 0.033, material: pet}     # clear bottom
      - {z_m: 0.030, r_m: 0.034, material: label}   # label band
      - {z_m: 0.130, r_m: 0.034, material: pet}     # shoulders
      - {z_m: 0.150, r_m: 0.030, material: pet}
      - {z_m: 0.172, r_m: 0.014, material: pet}     # neck
      - {z_m: 0.195, r_m: 0.014, material: cap, body: cap}   # underside of the cap
      - {z_m: 0.195, r_m: 0.016, material: cap, body: cap}   # cap
      - {z_m: 0.215, r_m: 0.016, material: cap, body: cap}
      - {z_m: 0.215, r_m: 0.000}
