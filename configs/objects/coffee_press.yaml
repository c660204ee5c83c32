# A French coffee press, about 0.7 l (a 76 mm jug, inside the PR2's 90 mm opening): a glass jug that is almost completely transparent except
# right at the bottom (a steel base band), with an opaque steel lid and a plastic plunger knob.
# The plunger (its rod and knob) slides through the lid: a grasp that holds only the plunger pulls
# it out and leaves the press on the table.
# Object frame: z up, origin at the centre of the footprint.
name: coffee_press
# The model is solid where the press is a full jug of coffee, so its densities are what the solid
# stands for (about 1.1 kg in all, as a filled 0.7 l press weighs): coffee in glass about
# 1,000 kg/m3 over the jug, a thin steel shell over the band and the lid about 2,000.
materials:
  glass: {transparent: true, relative_permittivity: 6.0, density_kg_m3: 1000}
  steel: {conductive: true, relative_permittivity: 1.0, density_kg_m3: 2000}
  plastic: {relative_permittivity: 2.5}
bodies:                 # pieces apart from the press itself (the jug, its base band and the lid)
  plunger: {detaches: true, when_lifted: slides out of the lid}
parts:
  - type: lathe
    segments: 64
    profile:            # radius by height, bottom to top; `material` paints the band up to the next point
      - {z_m: 0.000, r_m: 0.040, material: steel}    # base band
      - {z_m: 0.012, r_m: 0.040, material: steel}    # ledge where the jug sits in the band
      - {z_m: 0.012, r_m: 0.038, material: glass}    # the jug
      - {z_m: 0.180, r_m: 0.038, material: steel}    # underside of the lid's rim
      - {z_m: 0.180, r_m: 0.040, material: steel}    # lid
      - {z_m: 0.198, r_m: 0.040, material: steel}
      - {z_m: 0.200, r_m: 0.004, material: plastic, body: plunger}  # plunger rod
      - {z_m: 0.235, r_m: 0.004, material: plastic, body: plunger}  # knob
      - {z_m: 0.235, r_m: 0.012, material: plastic, body: plunger}
      - {z_m: 0.250, r_m: 0.012, material: plastic, body: plunger}
      - {z_m: 0.252, r_m: 0.000}
