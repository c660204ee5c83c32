# A real mesh: the French press of Debian's sweethome3d-furniture (BlendSwap, CC-BY; 26.5 cm tall
# in the catalogue, in centimetres with y up). Its glass jug is about 100 mm across, wider than
# the PR2's 90 mm opening, so what a hand can hold is the lid, the knob and the handle. The mesh is
# one piece: the knob does not come away from it. The file is not in this repository: run
# scripts/real-meshes (scripts/setup does) to extract it into meshes/ beside this file.
name: sh3d_coffee_press
materials:
  glass: {transparent: true, relative_permittivity: 6.0, density_kg_m3: 1000}  # full of coffee
  steel: {conductive: true, relative_permittivity: 1.0, density_kg_m3: 2000}   # a thin shell
  plastic: {relative_permittivity: 2.5}
parts:
  - type: mesh
    file: meshes/blendswap-cc-by/coffeePress/coffeePress.obj
    scale: 0.01
    up_axis: y
    materials: {Metal: steel, BlackPlastic: plastic}   # the file's own glass has opacity 0.25
