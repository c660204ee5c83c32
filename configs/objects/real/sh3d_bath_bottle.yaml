# A real mesh: the bath bottle `com_bath` of Debian's sweethome3d-furniture (Scopia; 12 cm tall in
# the catalogue, 21.4 file units with y up): clear plastic (opacity 0.54) round a liquid (0.82),
# both seen through, with an opaque cap. The file is not in this repository: run
# scripts/real-meshes (scripts/setup does) to extract it into meshes/ beside this file.
name: sh3d_bath_bottle
materials:
  cristal_c_etiq: {transparent: true, relative_permittivity: 3.0, density_kg_m3: 1040}  # full
  liquido: {transparent: true, relative_permittivity: 80.0, density_kg_m3: 1040}
parts:
  - type: mesh
    file: meshes/scopia/com_bath/com_bath.obj
    scale: 0.005615
    up_axis: y
