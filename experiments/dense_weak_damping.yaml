# yaml-language-server: $schema=../schemas/experiment.schema.json
# Dense sample of random_release with weaker compression damping: a sensitivity study, not the paper's protocol.
name: dense_weak_damping
description: >-
  Sensitivity of the Dense sample to the damping of the compression (README, "How close to the
  paper"): random_release's Dense sample with local damping 0.005 instead of 0.10 while it is
  held at 1 kPa and compressed through the p_T stages (Release unchanged: 0.10).
material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}   # Table 1, glass
samples:                            # section 3.1-3.2
  - name: dense
    packing: {kind: random, box_side_mm: 20.0, radius_mm: 0.5, initial_void_ratio: 2.0, seed: 1}
    mu_compression: 0.01
compression:
  p_T_kPa: [10, 100, 1000]
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  gas_speedup_max: 1     # the protocol its committed results were measured with (commit fadb7ba)
  damping: {model: local, coefficient: 0.005}   # the sensitivity: 0.10 in random_release
heating:
  dT_K: [1, 10, 50]
  modes: [fix, release]
release:                            # section 3.3, Release case
  mu: 0.35
  damping: {model: local, coefficient: 0.10}
output: {snapshots: all, directory: results/sensitivity/dense_weak_damping}   # not under results/ directly: thermodem table would average it into Dense
numerics: {density_scaling: 1.0e+5, timestep_factor: 0.2, stage_max_inertial_number: null, approach_max_inertial_number: null}   # as measured (fadb7ba)
