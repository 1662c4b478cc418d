kind: driveline_sweep
recorded: '2026-05-04T09:00:00Z'
rig: synthetic drive-line rig after [ISMA2018] (NRF52, PmodHB3, L18P003S05, AS5600)
operator: synthetic lab
notes: Generated constant-current stepped sweep; K_s and J0 from docs/equations.md section 4.5, load inertia
  from [ISMA2018, Tables 1-2].
load: {type: wing_1dof, name: example-wing4, inertia_kg_m2: 3.64e-07, length_m: 0.0633, mean_chord_m: 0.02,
  r3_hat: 0.57, n_wings: 2}
drive: {gear_ratio: 13.0, spring_Nm_per_rad: 0.009815, motor_resistance_ohm: 1.4, torque_constant_Nm_per_A: 0.00081}
excitation: {current_amplitude_A: 0.3, dwell_s: 2.5}
air: {density_kg_m3: 1.225}
synthetic:
  generator: fwav_ident.synth.driveline
  seed: 1
  truth:
    driveline: {J_s: 6.331e-07, B_l: 6.0e-06, C_D: 3.4}
