# The coffee press with its plunger taken out and a flat steel cover in place of the lid: every
# grasp now closes on the glass jug, so every grasp needs the pretouch sensor. Otherwise as
# coffee_press.yaml.
# Object frame: z up, origin at the centre of the footprint.
name: press_jug
# Solid in the model where the jug is full of coffee: densities as coffee_press.yaml's.
materials:
  glass: {transparent: true, relative_permittivity: 6.0, density_kg_m3: 1000}
  steel: {conductive: true, relative_permittivity: 1.0, density_kg_m3: 2000}
  plastic: {relative_permittivity: 2.5}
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
      - {z_m: 0.200, r_m: 0.000}
