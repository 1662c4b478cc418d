# Drive-line analyses of [ISMA2018, section 3.2]. Validated by
# src/fwav_ident/schemas/config_driveline.json. Every analysis reads only the fitted group files
# results/params/driveline/<load>.json. SI units unless a key names another.
driveline:
  # Load of the torque breakdown and the sensitivity studies ([ISMA2018] uses wing 4). When no group
  # of this name exists, the first wing_1dof group is used (workflow/rules/driveline.smk).
  reference_load: example-wing4
  # Load of the gear-ratio and spring analyses: the wing-4 gear-swap series (N = 10, 13, 16), whose
  # quadratic-damping-motor fit identifies the motor-side losses. Falls back to reference_load.
  sensitivity_load: example-wing4-gears
  # Load types of the constant-velocity power and efficiency curves (seed 001 Figs. 10-11: 1-DOF wings).
  analysis_load_types: [wing_1dof]
  # Frequency axis of the model curves. [Hz]
  frequency_Hz: {min: 16.0, max: 26.0, n: 201}
  # Wing-velocity amplitudes of the aerodynamic centre, r_ac = r3_hat * R_w. [m/s]
  velocity_amplitudes_m_s: [2.0, 3.0, 4.0, 5.0]
  # Wing velocity of the torque breakdown (Fig. 12) and of the sensitivity studies (Figs. 13-14). [m/s]
  torque_velocity_m_s: 3.0
  sensitivity_velocity_m_s: 3.0
  # Off-resonance cases of the torque breakdown, as multiples of f0. [-]
  off_resonance_factors: [0.85, 1.15]
  # Feasibility: motor current amplitude limit (an assumption for the 2.6 g, 7 mm motor; the rig's
  # sensor spans +-3 A), mechanical stroke limit ([ISMA2018, sec. 2.1.1]) and the useful flapping band
  # (docs/equations.md section 11 item 25) that an adapted natural frequency must stay in.
  current_limit_A: 1.0
  stroke_limit_deg: 90.0
  # Supply voltage that bounds the first-harmonic motor voltage R*i + K_t*N*phi_dot, used when the
  # sweeps' sidecars give no drive.supply_voltage_V: one LiPo cell, 3.7 V nominal (an assumption;
  # [ISMA2018] does not state the vehicle's supply). [V]
  supply_voltage_V: 3.7
  # Gear ratio of the spring study with the motor-side losses ([ISMA2018, section 3.2.4] uses the
  # rig's N = 13). [-]
  spring_gear_ratio: 13.0
  useful_band_Hz: [16.0, 26.0]
  # Discrete feasible gear ratios (Fig. 13), spring stiffness as multiples of the rig spring (Fig. 14),
  # and the vectorised gear x spring grid.
  gear_ratios: [1, 2, 3, 4, 6, 8, 9, 10, 11, 12, 13, 14, 15, 16, 18, 20, 22, 24, 26, 28, 30, 32, 36, 40]
  spring_factor: {min: 0.5, max: 2.0, n: 31}
  grid:
    gear_ratio: {min: 2.0, max: 40.0, n: 50}
    spring_factor: {min: 0.5, max: 2.0, n: 50}
  # Default form only (no quadratic-damping-motor fit): share of the identified linear damping on
  # the motor side, scaling with (N/N_ref)^2 when the gear ratio changes. 0 keeps B_l constant, as
  # [ISMA2018]'s model does.
  friction_motor_fraction: 0.0
  # Rotor inertia. [ISMA2018] prints 0.5 g cm^2 (5e-8 kg m^2), but with N = 13 that alone would put
  # N^2 J_m = 8.5e-6 kg m^2 on the load and f0 near 5 Hz, while Tables 1-2 need a whole drive-line
  # inertia J0 = 2.69e-7 kg m^2 (docs/equations.md section 4.5: that reading holds only N <= 2.3). We read it as
  # 0.5 g mm^2 (5e-10 kg m^2): N = 13 then gives N^2 J_m = 8.5e-8 and a gear inertia of 1.8e-7 kg m^2,
  # consistent with the tables and with the paper's N of about 13. The conclusions table also
  # reports the gear-ratio optimum under the printed reading.
  motor_inertia:
    reading: g_mm2
    readings:
      g_mm2: 5.0e-10
      g_cm2: 5.0e-8
  # Relative tolerance of the "at the natural frequency" claims. [-]
  claim_tolerance: 0.01
