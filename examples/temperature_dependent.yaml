# yaml-language-server: $schema=../schemas/experiment.schema.json
# Properties that change with temperature (docs/theory.md, "Properties that change with
# temperature"): Table 1's glass at T_0, with a shear modulus that falls and an expansion
# coefficient that rises with temperature. ILLUSTRATIVE VALUES, not a measured material: put a
# real material's table and its source here. A 108-sphere FCC lattice: 'thermodem run' takes
# seconds, and 'thermodem predict --card' uses the same material.
name: temperature_dependent
material:
  temperature_dependence:           # against T - T_0 [K], linear between rows
    dT_K:        [-50, 0, 50, 100]
    G_GPa:       [29.3, 29.0, 28.6, 28.1]
    alpha_per_K: [8.6e-6, 9.0e-6, 9.5e-6, 10.1e-6]
    source: illustrative values for the example, not a measured material
samples:
  - {name: fcc, packing: {kind: fcc, cells: 3, radius_mm: 0.5}, mu_compression: 0.0}
compression: {p_T_kPa: [100]}
heating: {dT_K: [10, 50], modes: [fix]}
