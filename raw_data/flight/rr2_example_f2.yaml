kind: flight
vehicle:
  mass_kg: 0.375
  wing: C
  battery_capacity_mAh: 850
command:
  flap_frequency_Hz: 4.0
synthetic:
  generator: fwav_ident.synth.flight
  seed: 2430
  truth:
    flight:
      flap_frequency_Hz: 4.0
      plunge_amplitude_rad: 0.39290696678908693
      plunge_amplitude_left_rad: 0.40290696678908694
      plunge_amplitude_right_rad: 0.3829069667890869
      airspeed_m_s: 5.5233
      segments:
      - - 35.0
        - 59.0
      - - 72.0
        - 98.0
      pitch_rad: 0.3489
      lift_N: 3.6775
      current_A: 3.5482
    vehicle:
      wing:
        name: C
        GJ_Nm2: 0.1512
        gk_k2: 2.5
        EI_Nm2: 0.477
      servo:
        a0: -1.02
        a1: 0.42
        b0: -18.3
        b1: 5.25
        i0: 0.35
        k_tau: 0.45
      geartrain:
        p0: 0.6
        p1: 0.004
        p2: 2.0e-05
        p_idle: 0.9
      solver:
        n_strips: 24
        n_steps: 128
        tolerance: 1.0e-06
      cruise:
        body_angle_rad: 0.34887
        airspeed_m_s: 5.52326
        lift_N: 3.6775
        net_thrust_N: 0.0
        mean_current_A: 3.54823
        achieved_amplitude_rad: 0.39291
        saturated_fraction: 0.0
      turn:
        body_angle_rad: 0.32733
        airspeed_m_s: 5.99074
        lift_N: 3.99275
        net_thrust_N: -8.0e-06
        mean_current_A: 3.60382
        achieved_amplitude_rad: 0.39291
        saturated_fraction: 0.0
