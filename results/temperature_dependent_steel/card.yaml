# The card as run by thermodem 0.2.3 (from experiments/temperature_dependent_steel.yaml); every default filled in.
name: temperature_dependent_steel
description: 'Carbon steel at 100 C with EN 1993-1-2''s E(T) and alpha(T) on the paper''s Medium random
  packing (N = 5093, three realisations): the DEM against eq. (14) generalised (T15) and against eq. (14)
  with T_0''s properties.'
material:
  G_GPa: 80.77
  nu: 0.3
  density_kg_m3: 7850.0
  alpha_per_K: 1.28e-05
  temperature_dependence:
    dT_K:
    - 0.0
    - 50.0
    G_GPa:
    - 80.77
    - 76.73
    nu: null
    alpha_per_K:
    - 1.28e-05
    - 1.32e-05
    source: EN 1993-1-2:2005 (Eurocode 3 part 1-2), 3.2.1 Table 3.1 (k_E = 1.000 at 100 C, 0.900 at 200
      C, E = 210 GPa at 20 C, nu = 0.3) and 3.4.1.1 (thermal elongation of carbon steel), at T_0 = 100
      C
samples:
- name: steel_1
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 41
  mu_compression: 0.1
- name: steel_2
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 42
  mu_compression: 0.1
- name: steel_3
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 43
  mu_compression: 0.1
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
  - 1.0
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
  snapshots: all
