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
      airspeed_m_s: 5.2
      segments:
      - - 35.0
        - 59.0
      - - 72.0
        - 98.0
