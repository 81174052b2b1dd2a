# The card as run by thermodem 0.2.3 (from experiments/temperature_dependent_medium.yaml); every default filled in.
name: temperature_dependent_medium
description: 'Temperature-dependent glass (illustrative table) on the paper''s Medium random packing at
  N = 1000, three realisations, 100 kPa, dT 10 and 50 K, Fix and Release: the DEM against eq. (14) generalised
  (T15).'
material:
  G_GPa: 29.0
  nu: 0.2
  density_kg_m3: 2700.0
  alpha_per_K: 9.0e-06
  temperature_dependence:
    dT_K:
    - -50.0
    - 0.0
    - 50.0
    - 100.0
    G_GPa:
    - 29.3
    - 29.0
    - 28.6
    - 28.1
    nu: null
    alpha_per_K:
    - 8.6e-06
    - 9.0e-06
    - 9.5e-06
    - 1.01e-05
    source: illustrative values (examples/temperature_dependent.yaml), not a measured material
samples:
- name: medium1000.a
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 301
  mu_compression: 0.1
- name: medium1000.b
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 302
  mu_compression: 0.1
- name: medium1000.c
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 303
  mu_compression: 0.1
compression:
  p_T_kPa:
  - 100.0
  approach_kPa: 1.0
  approach_max_strain_rate_per_s: 0.01
  max_strain_rate_per_s: 0.002
  approach_tolerance_factor: 10.0
  damping:
    model: local
    coefficient: 0.1
  approach_damping_from: reached
  gas_speedup_max: 100.0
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
  - 10.0
  - 50.0
  modes:
  - fix
  - release
paths: []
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
  density_scaling: 100000.0
  approach_density_scaling: null
  stage_max_inertial_number: 0.0003
  approach_max_inertial_number: 0.0003
  strain_rate_multiplier: 1.0
  skin_diameters: 0.1
  check_interval_steps: 200
  threads: null
  checkpoint_interval_s: 60.0
output:
  directory: ''
  snapshots: none
