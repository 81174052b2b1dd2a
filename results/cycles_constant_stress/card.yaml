# The card as run by thermodem 0.2.3 (from experiments/cycles_constant_stress.yaml); every default filled in.
name: cycles_constant_stress
description: 'Thermal cycles (issue 23), constant stress: the servo holds p_T, the volume changes: Medium
  and Loose random packings at p_T = 100 kPa, 20 cycles of 10 / 30 / 50 K, three realisations at N = 1000
  and one at N = 5093.'
material:
  G_GPa: 29.0
  nu: 0.2
  density_kg_m3: 2700.0
  alpha_per_K: 9.0e-06
samples:
- name: medium1000.a
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 101
  mu_compression: 0.1
- name: medium1000.b
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 102
  mu_compression: 0.1
- name: medium1000.c
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 103
  mu_compression: 0.1
- name: medium5093.a
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 104
  mu_compression: 0.1
- name: loose1000.a
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 201
  mu_compression: 0.34
- name: loose1000.b
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 202
  mu_compression: 0.34
- name: loose1000.c
  packing:
    kind: random
    n_particles: 1000
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 203
  mu_compression: 0.34
- name: loose5093.a
  packing:
    kind: random
    n_particles: null
    box_side_mm: 20.0
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 204
  mu_compression: 0.34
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
heating: null
paths:
- name: a10
  temperatures_K: null
  cycles:
    n: 20
    amplitude_K: 10.0
    start: heat
  application: step
  ramp_rate_K_per_s: null
  boundary: constant_stress
- name: a30
  temperatures_K: null
  cycles:
    n: 20
    amplitude_K: 30.0
    start: heat
  application: step
  ramp_rate_K_per_s: null
  boundary: constant_stress
- name: a50
  temperatures_K: null
  cycles:
    n: 20
    amplitude_K: 50.0
    start: heat
  application: step
  ramp_rate_K_per_s: null
  boundary: constant_stress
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
