# The card as run by thermodem 0.2.1 (from experiments/random_release_seeds_ds1e4.yaml); every default filled in.
name: random_release_seeds_ds1e4
description: 'Morimoto, O''Sullivan & Taborda - random packings grown by random sequential addition in
  a 20 mm periodic cube to e = 2.0 (5093 spheres), compressed with mu = 0.01 / 0.10 / 0.34, then heated:
  Fix (centres fixed) and Release (particles move with mu = 0.35).'
material:
  G_GPa: 29.0
  nu: 0.2
  density_kg_m3: 2700.0
  alpha_per_K: 9.0e-06
samples:
- name: dense.b
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 11
  mu_compression: 0.01
- name: medium.b
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 12
  mu_compression: 0.1
- name: loose.b
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 13
  mu_compression: 0.34
- name: dense.c
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 21
  mu_compression: 0.01
- name: medium.c
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 22
  mu_compression: 0.1
- name: loose.c
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 23
  mu_compression: 0.34
compression:
  p_T_kPa:
  - 10.0
  - 100.0
  - 1000.0
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  approach_tolerance_factor: 10.0
  damping:
    model: local
    coefficient: 0.1
  approach_damping_from: reached
  gas_speedup_max: 1.0
  gas_speedup_pressure_fraction: 0.1
  servo_gain: 0.3
  servo_secant_floor: 0.02
  stress_tolerance: 0.001
  unbalanced_force_tolerance: 0.001
  kinetic_energy_ratio_tolerance: 1.0e-05
  kinetic_energy_criterion: translational
  consecutive_checks: 3
  max_steps_per_stage: 5000000
heating:
  dT_K:
  - 1.0
  - 10.0
  - 50.0
  modes:
  - fix
  - release
release:
  mu: 0.35
  damping:
    model: local
    coefficient: 0.1
  p_rel_change_tolerance: 1.0e-05
  window_steps: 2000
  unbalanced_force_tolerance: 0.0001
  max_steps: 2000000
numerics:
  preset: null
  timestep_factor: 0.2
  density_scaling: 10000.0
  approach_density_scaling: null
  stage_max_inertial_number: null
  approach_max_inertial_number: null
  strain_rate_multiplier: 1.0
  skin_diameters: 0.1
  check_interval_steps: 200
  threads: null
  checkpoint_interval_s: 60.0
output:
  directory: results/sensitivity/random_release_seeds_ds1e4
  snapshots: all
