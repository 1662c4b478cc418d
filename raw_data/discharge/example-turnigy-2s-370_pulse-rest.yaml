kind: discharge
recorded: '2026-11-02T10:00:00Z'
rig: 'synthetic bench: programmable load + 20 Hz logger'
notes: 'pulse-and-rest test: 0.37/1.5/3.0/4.5/0.75 A (1 to 12 C) pulses of 40/20/15/10/30 s with 45 s
  rests'
battery: {type: example-turnigy-2s-370, cells_series: 2, capacity_mAh: 370.0, mass_g: 24.0, serial: P04,
  initial_soc: 1.0, cutoff_V_per_cell: 3.0}
columns:
  time: {name: 't [s]', unit: s}
  voltage: {name: 'U [mV]', unit: mV}
  current: {name: 'I [A]', unit: A}
synthetic:
  generator: fwav_ident.synth.discharge
  seed: 2329
  truth:
    battery: {K1: 0.012, K2: 1.25, tau_b: 25.0, r0: 0.008, ocv_e0: 0.8, ocv_e1: 25.0, ocv_c0: 3.55, ocv_c1: 0.75,
      ocv_c2: -0.85, ocv_c3: 0.75}
