# yaml-language-server: $schema=../schemas/experiment.schema.json
# Two more realisations (other RSA seeds) of random_release_ds1e4's samples (density scaling 1e4):
# `thermodem table results/sensitivity/random_release_ds1e4 results/sensitivity/random_release_seeds_ds1e4`
# reports each cell as the mean ± standard deviation over the three realisations (README).
name: random_release_seeds_ds1e4
description: >-
  Morimoto, O'Sullivan & Taborda - random packings grown by random sequential addition in a
  20 mm periodic cube to e = 2.0 (5093 spheres), compressed with mu = 0.01 / 0.10 / 0.34, then
  heated: Fix (centres fixed) and Release (particles move with mu = 0.35).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:                            # section 3.1-3.2, two more realisations of each
  - name: dense.b
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 11}
    mu_compression: 0.01
  - name: medium.b
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 12}
    mu_compression: 0.10
  - name: loose.b
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 13}
    mu_compression: 0.34
  - name: dense.c
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 21}
    mu_compression: 0.01
  - name: medium.c
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 22}
    mu_compression: 0.10
  - name: loose.c
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 23}
    mu_compression: 0.34
compression:
  p_T_kPa: [10, 100, 1000]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  gas_speedup_max: 1     # the protocol its committed results were measured with (commit fadb7ba)
  damping: {model: local, coefficient: 0.10}
heating:
  dT_K: [1, 10, 50]
  modes: [fix, release]
release:                            # section 3.3, Release case
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
output: {snapshots: all, directory: results/sensitivity/random_release_seeds_ds1e4}
numerics: {density_scaling: 1.0e+4, timestep_factor: 0.2, stage_max_inertial_number: null, approach_max_inertial_number: null}   # as measured (fadb7ba)
