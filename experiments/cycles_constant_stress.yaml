# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 23, the thermal-cycle study (constant stress: the servo holds p_T, the volume changes). The
# paper's Medium (mu 0.10) and Loose (mu 0.34) random packings, compressed to p_T = 100 kPa by the
# protocol of random_release.yaml (same material, compression, release and numerics), then 20
# thermal cycles T_0 -> T_0 + A -> T_0 at A = 10, 30 and 50 K, each temperature applied as a step.
# Three realisations at N = 1000 (medium1000.a/b/c, loose1000.a/b/c: 'thermodem table' reports their
# mean +- sd) and one at the paper's N = 5093 (20 mm cube), all with seeds of their own (not those
# of random_release*.yaml). cycles_fixed_cell.yaml and cycles_constant_stress.yaml share these
# samples: run together, the compressed states are computed once. 'thermodem table
# results/cycles_constant_stress --figure' writes the per-segment tables, the values after each
# cycle and cycles.png.
name: cycles_constant_stress
description: >-
  Thermal cycles (issue 23), constant stress: the servo holds p_T, the volume changes:
  Medium and Loose random packings at p_T = 100 kPa, 20 cycles of 10 / 30 / 50 K, three
  realisations at N = 1000 and one at N = 5093.
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - name: medium1000.a
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 101}
    mu_compression: 0.10
  - name: medium1000.b
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 102}
    mu_compression: 0.10
  - name: medium1000.c
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 103}
    mu_compression: 0.10
  - name: medium5093.a
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 104}
    mu_compression: 0.10
  - name: loose1000.a
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 201}
    mu_compression: 0.34
  - name: loose1000.b
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 202}
    mu_compression: 0.34
  - name: loose1000.c
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 203}
    mu_compression: 0.34
  - name: loose5093.a
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 204}
    mu_compression: 0.34
compression:
  p_T_kPa: [100]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  damping: {model: local, coefficient: 0.10}
release:                            # the dynamics of every segment (as random_release's Release)
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
paths:
  - name: a10
    cycles: {n: 20, amplitude_K: 10, start: heat}
    boundary: constant_stress
  - name: a30
    cycles: {n: 20, amplitude_K: 30, start: heat}
    boundary: constant_stress
  - name: a50
    cycles: {n: 20, amplitude_K: 50, start: heat}
    boundary: constant_stress
output: {snapshots: none}           # segments keep theirs anyway: each is the next one's input
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2}
