# yaml-language-server: $schema=../schemas/experiment.schema.json
# The paper's regular packings (Table 1, Tables 2-3): FCC and SC, frictionless, Fix only.
name: regular_fix
description: >-
  Morimoto, O'Sullivan & Taborda - regular packings. FCC (3 cells per side, 108 spheres) and
  SC (5 cells per side, 125 spheres, the paper's N), compressed frictionless to each p_T, then
  heated with the particle centres fixed.
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - {name: fcc, packing: {kind: fcc, cells: 3, radius_mm: 0.5}, mu_compression: 0.0}
  - {name: sc, packing: {kind: sc, cells: 5, radius_mm: 0.5}, mu_compression: 0.0}
compression:                        # section 3.2
  p_T_kPa: [10, 100, 1000]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  damping: {model: local, coefficient: 0.10}
heating:                            # section 3.3 (dT = 0 gives Table 2's first row)
  dT_K: [0, 1, 10, 50]
  modes: [fix]
output: {snapshots: all}
