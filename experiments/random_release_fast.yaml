# yaml-language-server: $schema=../schemas/experiment.schema.json
# random_release at the `fast` numerics preset (time-step factor 0.3): the speed/accuracy trade measured (README).
name: random_release_fast
description: >-
  The campaign of random_release.yaml at numerics preset 'fast' (time-step factor 0.3 instead
  of 0.2, density scaling 1e5 as there): a measured speed/accuracy trade, not the default. Morimoto, O'Sullivan & Taborda - random packings grown by random sequential addition in a
  20 mm periodic cube to e = 2.0 (5093 spheres), compressed with mu = 0.01 / 0.10 / 0.34, then
  heated: Fix (centres fixed) and Release (particles move with mu = 0.35).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:                            # section 3.1-3.2
  - name: dense
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 1}
    mu_compression: 0.01
  - name: medium
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 2}
    mu_compression: 0.10
  - name: loose
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 3}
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
output: {snapshots: all, directory: results/sensitivity/random_release_fast}   # not under results/ directly: thermodem table would average it in
numerics: {preset: fast, stage_max_inertial_number: null, approach_max_inertial_number: null}   # as measured (fadb7ba)
