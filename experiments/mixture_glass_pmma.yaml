# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24: a mixture of two materials with a large mismatch in G and alpha: the paper's glass
# beads (Table 1: G = 29 GPa, alpha = 9e-6 1/K) with PMMA beads (G = 1.1 GPa, alpha = 7e-5 1/K,
# thermodem predict --material list), one radius R = 0.5 mm, half the solid volume each; three
# realisations. Otherwise the Medium packing of experiments/random_release.yaml (RSA to e = 2.0,
# mu = 0.10 in compression). DEM against eq. (14) with mean values (T26) and the mixture's
# generalisation (T20-T21, docs/theory.md).
name: mixture_glass_pmma
description: >-
  Glass (Table 1) with PMMA, half the volume each, R = 0.5 mm, N = 5093, RSA to e = 2.0,
  compressed with mu = 0.10, heated (Fix and Release): DEM against eq. (14) with mean values
  and its generalisation to mixtures.
samples:
  - name: gp_1
    packing: &mix
      kind: random
      n_particles: 5093
      initial_void_ratio: 2.0
      seed: 31
      species_fraction_by: volume
      species:
        - {name: glass, material: glass, fraction: 0.5}
        - {name: pmma, material: pmma, fraction: 0.5}
    mu_compression: 0.10            # Medium-like
  - name: gp_2
    packing: {<<: *mix, seed: 32}
    mu_compression: 0.10
  - name: gp_3
    packing: {<<: *mix, seed: 33}
    mu_compression: 0.10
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
