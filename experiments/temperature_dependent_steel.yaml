# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24: a temperature-dependent material with its source, validated as the paper validated
# eq. (14): structural carbon steel shot at T_0 = 100 C, heated by up to 50 K, with EN 1993-1-2's
# properties (Eurocode 3, structural fire design, section 3.2):
#   E(T) = k_E(T) x 210 GPa, k_E linear from 1.000 at 100 C to 0.900 at 200 C (Table 3.1),
#     nu = 0.3, so G = E / 2.6: 80.77 GPa at 100 C, 76.73 GPa at 150 C;
#   thermal elongation dl/l = 1.2e-5 T + 0.4e-8 T^2 - 2.416e-4 (T in C, 20-750 C), so
#     alpha = 1.2e-5 + 0.8e-8 T: 1.28e-5 1/K at 100 C, 1.32e-5 at 150 C (linear, as the table).
# Density 7850 kg/m^3 (EN 1993-1-1). The Medium protocol of experiments/random_release.yaml,
# N = 5093, three realisations, p_T = 10, 100, 1000 kPa, dT = 1, 10, 50 K, Fix and Release.
name: temperature_dependent_steel
description: >-
  Carbon steel at 100 C with EN 1993-1-2's E(T) and alpha(T) on the paper's Medium random
  packing (N = 5093, three realisations): the DEM against eq. (14) generalised (T15) and against
  eq. (14) with T_0's properties.
material:
  G_GPa: 80.77
  nu: 0.30
  density_kg_m3: 7850
  alpha_per_K: 1.28e-5
  temperature_dependence:           # against T - T_0 [K], T_0 = 100 C; linear between rows
    dT_K:        [0, 50]
    G_GPa:       [80.77, 76.73]
    alpha_per_K: [1.28e-5, 1.32e-5]
    source: >-
      EN 1993-1-2:2005 (Eurocode 3 part 1-2), 3.2.1 Table 3.1 (k_E = 1.000 at 100 C, 0.900 at
      200 C, E = 210 GPa at 20 C, nu = 0.3) and 3.4.1.1 (thermal elongation of carbon steel),
      at T_0 = 100 C
samples:
  - name: steel_1
    packing: {kind: random, n_particles: 5093, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 41}
    mu_compression: 0.10
  - name: steel_2
    packing: {kind: random, n_particles: 5093, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 42}
    mu_compression: 0.10
  - name: steel_3
    packing: {kind: random, n_particles: 5093, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 43}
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
release:
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
output: {snapshots: all}
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2}   # as experiments/random_release.yaml
