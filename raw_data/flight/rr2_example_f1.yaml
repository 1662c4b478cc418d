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
      airspeed_m_s: 5.0
      segments:
      - - 22.0
        - 43.0
      - - 56.0
        - 80.0
