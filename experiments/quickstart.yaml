# yaml-language-server: $schema=../schemas/experiment.schema.json
# A small run (about a minute): one FCC lattice and one 400-sphere random packing at 100 kPa.
name: quickstart
description: >-
  Smoke test of the whole pipeline: FCC (108 spheres) and a 400-sphere random packing
  (mu = 0.10 in compression), p_T = 100 kPa, dT = 1 / 10 / 50 K, Fix and Release.
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}
samples:
  - {name: fcc, packing: {kind: fcc, cells: 3, radius_mm: 0.5}, mu_compression: 0.0}
  - {name: random400, packing: {kind: random, n_particles: 400, seed: 0}, mu_compression: 0.10}
compression:
  p_T_kPa: [100]
heating:
  dT_K: [1, 10, 50]
  modes: [fix, release]
