kind: wing_bench
rig: 'synthetic wing bench: wing pair on a 6-axis load cell, servo-driven'
notes: 6 dwells (3/4/5 Hz x 0.35/0.5 rad), 2.5 s rests; generated at 32 strips x 256 steps; load-cell
  noise 0.02 N RMS, zero drift 0.05 N linear + 0.01 N slow sine; encoder 0.1 deg
servo: {model: example-futaba-s9352hv}
wing: {name: A}
stand: {airspeed_m_s: 7.0, mount_angle_rad: 0.3, load_cell: ATI Nano17 (synthetic), tare: rests}
columns:
  time: {name: 't [s]', unit: s}
  lift: {name: 'Fz [N]', unit: N, scale: -1}
  thrust: {name: 'Fx [N]', unit: N}
  angle: {name: 'enc [deg]', unit: deg}
synthetic:
  generator: fwav_ident.synth.wing_bench
  seed: 2534
  truth:
    wing: {GJ_Nm2: 0.0504, gk_k2: 2.5, EI_Nm2: 0.477}
