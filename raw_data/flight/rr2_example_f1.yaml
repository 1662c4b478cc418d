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
      plunge_amplitude_rad: 0.39709303321091305
      plunge_amplitude_left_rad: 0.40709303321091306
      plunge_amplitude_right_rad: 0.3870930332109131
      airspeed_m_s: 5.4746
      segments:
      - - 22.0
        - 43.0
      - - 56.0
        - 80.0
      pitch_rad: 0.355
      lift_N: 3.6775
      current_A: 3.5739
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
        body_angle_rad: 0.35501
        airspeed_m_s: 5.47456
        lift_N: 3.6775
        net_thrust_N: 0.0
        mean_current_A: 3.5739
        achieved_amplitude_rad: 0.39709
        saturated_fraction: 0.0
      turn:
        body_angle_rad: 0.33336
        airspeed_m_s: 5.93211
        lift_N: 3.99275
        net_thrust_N: -8.0e-06
        mean_current_A: 3.62672
        achieved_amplitude_rad: 0.39709
        saturated_fraction: 0.0
