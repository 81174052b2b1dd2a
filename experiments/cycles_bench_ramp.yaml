# yaml-language-server: $schema=../schemas/experiment.schema.json
# Issue 23's benchmark (a measurement, not a test): the paper's Medium packing at N = 1000,
# compressed to 100 kPa, then 20 thermal cycles of 30 K in a fixed cell, each temperature applied
# as a step. cycles_bench_ramp.yaml is the same path applied as a ramp. Time both from empty:
#   thermodem run experiments/cycles_bench_step.yaml --out /tmp/bench23
#   thermodem run experiments/cycles_bench_ramp.yaml --out /tmp/bench23
# (the second reuses the first's compressed state: its wall time is the path alone). Figures:
# docs/cycles.md, "Speed".
name: cycles_bench_ramp
description: >-
  Benchmark: Medium (mu 0.10), N = 1000, 100 kPa, 20 cycles of 30 K, fixed cell, ramp at the default rate.
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:
  - name: medium1000
    packing: {kind: random, n_particles: 1000, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 111}
    mu_compression: 0.10
compression:
  p_T_kPa: [100]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  damping: {model: local, coefficient: 0.10}
release:
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
paths:
  - name: a30
    cycles: {n: 20, amplitude_K: 30, start: heat}
    boundary: fixed_cell
    application: ramp
output: {snapshots: none}
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2}
