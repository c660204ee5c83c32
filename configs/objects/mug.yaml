# An opaque ceramic mug, about 0.3 l: 80 mm across and 95 mm tall, open at the top, with 4 mm
# walls, a flat 6 mm bottom and a handle on its +x side.
# Object frame: z up, origin at the centre of the footprint (on the mug's axis).
name: mug
materials:
  ceramic: {relative_permittivity: 6.0}   # hollow as modelled: ceramic's own density and friction
parts:
  - type: lathe
    segments: 64
    profile:            # the outside up, over the rim, the inside down to the floor
      - {z_m: 0.000, r_m: 0.040, material: ceramic}  # outside wall
      - {z_m: 0.095, r_m: 0.040, material: ceramic}  # rim
      - {z_m: 0.095, r_m: 0.036, material: ceramic}  # inside wall
      - {z_m: 0.006, r_m: 0.036, material: ceramic}  # floor
      - {z_m: 0.006, r_m: 0.000}
  # The handle: a 10 mm tube bent round a 27 mm arc centred on the outside wall, a little over
  # half a turn so that both ends sink into the wall (not through it): 22 mm of clear space
  # inside, reaching 72 mm from the axis, from 18 mm to 82 mm up.
  - type: torus
    major_radius_m: 0.027
    minor_radius_m: 0.005
    sweep_rad: 3.3416   # pi + 0.2
    axis: y
    segments: 32
    tube_segments: 16
    material: ceramic
    offset_m: [0.040, 0.0, 0.050]
