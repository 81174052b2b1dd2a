# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 24, a first check of eq. (14) generalised to temperature-dependent properties (T15 in
# docs/theory.md) on random packings: the paper's Medium sample (mu 0.10) at N = 1000, three
# realisations, compressed to 100 kPa by the protocol of random_release.yaml, heated by 10 and
# 50 K (Fix and Release) with the ILLUSTRATIVE table of examples/temperature_dependent.yaml
# (G falling 1.4 % and alpha rising 5.6 % over 50 K; not a measured material). 'thermodem
# table' reports each heating's DEM dp beside (T15) (p_analytical_kPa).
name: temperature_dependent_medium
description: >-
  Temperature-dependent glass (illustrative table) on the paper's Medium random packing at
  N = 1000, three realisations, 100 kPa, dT 10 and 50 K, Fix and Release: the DEM against eq. (14)
  generalised (T15).
material:
  temperature_dependence:           # against T - T_0 [K], linear between rows
    dT_K:        [-50, 0, 50, 100]
    G_GPa:       [29.3, 29.0, 28.6, 28.1]
    alpha_per_K: [8.6e-6, 9.0e-6, 9.5e-6, 10.1e-6]
    source: illustrative values (examples/temperature_dependent.yaml), not a measured material
samples:
  - name: medium1000.a
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 301}
    mu_compression: 0.10
  - name: medium1000.b
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 302}
    mu_compression: 0.10
  - name: medium1000.c
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 303}
    mu_compression: 0.10
compression:
  p_T_kPa: [100]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  damping: {model: local, coefficient: 0.10}
heating:
  dT_K: [10, 50]
  modes: [fix, release]
release:
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
output: {snapshots: none}
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2}
