kind: dynamometer
recorded: '2026-03-14T10:22:00Z'
rig: synthetic ARL-style dynamometer (hysteresis brake, inline torque cell)
notes: bench supply set to 7.4 V; 30 mOhm leads, so the logged supply sags with current
servo: {model: example-futaba-s9352hv}
columns:
  time: {name: Time (ms), unit: ms}
  voltage: {name: 'Supply [mV]', unit: mV}
  current: {name: 'Current [mA]', unit: mA}
  torque: {name: 'Torque [mN*m]', unit: mN*m}
  speed: {name: 'Speed [rpm]', unit: rpm}
synthetic:
  generator: fwav_ident.synth.dynamometer
  seed: 2026
  truth:
    servo: {a0: -1.02, a1: 0.42, b0: -18.3, b1: 5.25, i0: 0.35, k_tau: 0.45}
