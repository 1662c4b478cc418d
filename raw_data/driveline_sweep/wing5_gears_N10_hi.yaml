kind: driveline_sweep
recorded: '2026-05-06T09:00:00Z'
rig: synthetic drive-line rig after ISMA2018 (NRF52, PmodHB3, L18P003S05, AS5600), gear pair N = 10
operator: synthetic lab
notes: Generated constant-current stepped sweep of a gear-swap series (same wing, spring and motor; form
  quadratic-damping-motor); magnitudes and sources in fwav_ident.synth.driveline_motor.
load: {type: wing_1dof, name: example-wing5-gears, inertia_kg_m2: 3.4e-07, length_m: 0.06, mean_chord_m: 0.019,
  r3_hat: 0.57, n_wings: 2}
drive: {gear_ratio: 10.0, spring_Nm_per_rad: 0.009815, motor_resistance_ohm: 1.4, torque_constant_Nm_per_A: 0.00081,
  no_load_current_A: 0.04, supply_voltage_V: 3.7}
excitation: {current_amplitude_A: 0.3, dwell_s: 2.5}
air: {density_kg_m3: 1.225}
synthetic:
  generator: fwav_ident.synth.driveline_motor
  seed: 1
  truth:
    driveline: {J_load: 5.246e-07, J_m: 5.0e-10, B_load: 1.0e-06, B_m: 5.0e-09, T_c: 1.0e-05, C_D: 3.4,
      w_eps: 0.3, J_s: 5.746e-07}
