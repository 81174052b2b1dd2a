# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24: a real sand's grading curve. Leighton Buzzard sand, Fraction B: the fraction passing
# the 1.18 mm sieve and retained on the 0.600 mm sieve (BS 1881-131 / BS EN 196-1 standard sands;
# 14/25 mesh), D50 ~ 0.85 mm, uniformity coefficient ~1.3. The intermediate points (0.710,
# 0.850, 1.000 mm) are a representative log-linear curve within those limits, not a lab's
# certificate: replace them by the batch's own sieve analysis. Sizes are NOT scaled: the mean
# radius is 0.41 mm (eq. 14 does not depend on the radius). Three realisations.
name: poly_grading
description: >-
  Leighton Buzzard Fraction B grading curve (0.600-1.18 mm), N = 5093, RSA to e = 2.0,
  compressed with mu = 0.10, heated (Fix and Release): DEM against eq. (14) and its
  generalisation (docs/theory.md).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - name: lbb_1
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 41
      size_distribution: {kind: grading, by: mass, sieves: [{size_mm: 0.600, passing_percent: 0}, {size_mm: 0.710, passing_percent: 10}, {size_mm: 0.850, passing_percent: 50}, {size_mm: 1.000, passing_percent: 90}, {size_mm: 1.180, passing_percent: 100}]}
    mu_compression: 0.10            # Medium-like
  - name: lbb_2
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 42
      size_distribution: {kind: grading, by: mass, sieves: [{size_mm: 0.600, passing_percent: 0}, {size_mm: 0.710, passing_percent: 10}, {size_mm: 0.850, passing_percent: 50}, {size_mm: 1.000, passing_percent: 90}, {size_mm: 1.180, passing_percent: 100}]}
    mu_compression: 0.10            # Medium-like
  - name: lbb_3
    packing:
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 43
      size_distribution: {kind: grading, by: mass, sieves: [{size_mm: 0.600, passing_percent: 0}, {size_mm: 0.710, passing_percent: 10}, {size_mm: 0.850, passing_percent: 50}, {size_mm: 1.000, passing_percent: 90}, {size_mm: 1.180, passing_percent: 100}]}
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
