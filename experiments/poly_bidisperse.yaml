# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24: bidisperse random packings, size ratio 2 (R = 0.4 and 0.8 mm), half the solid
# volume in each size; three realisations. Otherwise the Medium packing of random_release.yaml.
name: poly_bidisperse
description: >-
  Bidisperse spheres, size ratio 2, equal volume fractions, N = 5093, RSA to e = 2.0,
  compressed with mu = 0.10, heated (Fix and Release): DEM against eq. (14) and its
  generalisation (docs/theory.md).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - name: bi_1
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 31
      size_distribution: {kind: discrete, by: volume, sizes: [{radius_mm: 0.4, fraction: 0.5}, {radius_mm: 0.8, fraction: 0.5}]}
    mu_compression: 0.10            # Medium-like
  - name: bi_2
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 32
      size_distribution: {kind: discrete, by: volume, sizes: [{radius_mm: 0.4, fraction: 0.5}, {radius_mm: 0.8, fraction: 0.5}]}
    mu_compression: 0.10            # Medium-like
  - name: bi_3
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 33
      size_distribution: {kind: discrete, by: volume, sizes: [{radius_mm: 0.4, fraction: 0.5}, {radius_mm: 0.8, fraction: 0.5}]}
    mu_compression: 0.10            # Medium-like
compression:
  p_T_kPa: [10, 100, 1000]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  damping: {model: local, coefficient: 0.10}
heating:
  dT_K: [1, 10, 50]
  modes: [fix, release]
release:                            # section 3.3, Release case
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
output: {snapshots: all}
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2}   # as experiments/random_release.yaml
