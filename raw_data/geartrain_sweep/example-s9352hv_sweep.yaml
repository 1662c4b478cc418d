kind: geartrain_sweep
recorded: '2026-03-15T09:10:00Z'
rig: synthetic unloaded servo stand, AS5600 encoder at the output shaft
notes: linear chirp 1-4 Hz, 0.6 rad amplitude, after one stationary second
servo: {model: example-futaba-s9352hv}
encoder: {counts_per_rev: 4096}
command: {amplitude_rad: 0.6}
columns:
  time: {name: 'Time [s]', unit: s}
  voltage: {name: 'Vbus [V]', unit: V}
  current: {name: 'Ibus [mA]', unit: mA}
  encoder_count: {name: AS5600 raw}
  drive_frequency: {name: 'f_cmd [Hz]', unit: Hz}
synthetic:
  generator: fwav_ident.synth.geartrain
  seed: 2127
  truth:
    geartrain: {p0: 0.6, p1: 0.004, p2: 2.0e-05, p_idle: 0.9}
