# The card as run by thermodem 0.2.3 (from experiments/mixture_glass_pmma.yaml); every default filled in.
name: mixture_glass_pmma
description: 'Glass (Table 1) with PMMA, half the volume each, R = 0.5 mm, N = 5093, RSA to e = 2.0, compressed
  with mu = 0.10, heated (Fix and Release): DEM against eq. (14) with mean values and its generalisation
  to mixtures.'
material:
  G_GPa: 29.0
  nu: 0.2
  density_kg_m3: 2700.0
  alpha_per_K: 9.0e-06
samples:
- name: gp_1
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 31
    species:
    - name: glass
      material:
        G_GPa: 29.0
        nu: 0.2
        density_kg_m3: 2700.0
        alpha_per_K: 9.0e-06
      fraction: 0.5
    - name: pmma
      material:
        G_GPa: 1.1
        nu: 0.37
        density_kg_m3: 1190.0
        alpha_per_K: 7.0e-05
      fraction: 0.5
    species_fraction_by: volume
  mu_compression: 0.1
- name: gp_2
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 32
    species:
    - name: glass
      material:
        G_GPa: 29.0
        nu: 0.2
        density_kg_m3: 2700.0
        alpha_per_K: 9.0e-06
      fraction: 0.5
    - name: pmma
      material:
        G_GPa: 1.1
        nu: 0.37
        density_kg_m3: 1190.0
        alpha_per_K: 7.0e-05
      fraction: 0.5
    species_fraction_by: volume
  mu_compression: 0.1
- name: gp_3
  packing:
    kind: random
    n_particles: 5093
    box_side_mm: null
    radius_mm: 0.5
    radius_spread: 0.0
    initial_void_ratio: 2.0
    seed: 33
    species:
    - name: glass
      material:
        G_GPa: 29.0
        nu: 0.2
        density_kg_m3: 2700.0
        alpha_per_K: 9.0e-06
      fraction: 0.5
    - name: pmma
      material:
        G_GPa: 1.1
        nu: 0.37
        density_kg_m3: 1190.0
        alpha_per_K: 7.0e-05
      fraction: 0.5
    species_fraction_by: volume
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
