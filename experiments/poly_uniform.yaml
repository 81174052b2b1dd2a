# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24: polydisperse random packings, uniform in radius (by number) with widths
# R_max/R_min = 1.5, 2 and 3 about the paper's mean radius 0.5 mm; three realisations each.
# Otherwise the Medium packing of experiments/random_release.yaml (e = 2.0 by RSA, mu = 0.10).
name: poly_uniform
description: >-
  Uniform radius distributions of width 1.5, 2 and 3 (mean R = 0.5 mm), N = 5093, RSA to e = 2.0,
  compressed with mu = 0.10, heated (Fix and Release): DEM against eq. (14) and its
  generalisation (docs/theory.md).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - name: w1p5_1
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 11
      size_distribution: {kind: uniform, radius_min_mm: 0.4, radius_max_mm: 0.6, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w1p5_2
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 12
      size_distribution: {kind: uniform, radius_min_mm: 0.4, radius_max_mm: 0.6, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w1p5_3
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 13
      size_distribution: {kind: uniform, radius_min_mm: 0.4, radius_max_mm: 0.6, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w2_1
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 14
      size_distribution: {kind: uniform, radius_min_mm: 0.333333, radius_max_mm: 0.666667, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w2_2
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 15
      size_distribution: {kind: uniform, radius_min_mm: 0.333333, radius_max_mm: 0.666667, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w2_3
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 16
      size_distribution: {kind: uniform, radius_min_mm: 0.333333, radius_max_mm: 0.666667, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w3_1
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 17
      size_distribution: {kind: uniform, radius_min_mm: 0.25, radius_max_mm: 0.75, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w3_2
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 18
      size_distribution: {kind: uniform, radius_min_mm: 0.25, radius_max_mm: 0.75, by: number}
    mu_compression: 0.10            # Medium-like
  - name: w3_3
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 19
      size_distribution: {kind: uniform, radius_min_mm: 0.25, radius_max_mm: 0.75, by: number}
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
