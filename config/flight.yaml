# Flight-recorder analysis and validation. Validated by src/fwav_ident/schemas/config_flight.json.
# All values SI (rad, m/s, s, Hz).

flight:
  segments:                       # a steady-cruise stretch keeps every available state inside its band
    max_abs_roll_rad: 0.15        # |bank| <= 8.6 deg
    pitch_min_rad: -0.3
    pitch_max_rad: 0.7            # [Roberts2019]'s flights trim near 0.35 rad
    max_abs_heading_rate_rad_s: 0.15   # a turn exceeds it
    max_abs_climb_m_s: 0.6
    min_duration_s: 5.0           # >= 20 cycles at 4 Hz
    smooth_s: 1.0                 # moving mean over several flapping periods before the bands
    edge_s: 0.5                   # removed at each end of a stretch
    grid_Hz: 20.0

  plunge:                         # harmonic fit of each wing's plunge angle at its spectral peak
    f_min_Hz: 0.5
    f_max_Hz: 30.0
    n_harmonics: 3
    min_cycles: 5.0
    min_airspeed_m_s: 0.5         # no Strouhal number below it
    cycle_points: 100

  # Semi-span R (root hinge to tip) per wing for St = f * 2 R cos(phi_mean) sin(Phi) / U. Empty:
  # taken from the vehicle model's geometry, vehicle.wings.<wing>.semispan_m (config/vehicle.yaml).
  # An entry here, e.g. {C: {semi_span_m: 0.58}}, overrides it for the flight analysis only.
  wings: {}

  validation:                     # coupled model at each segment's measured conditions
    enabled: true
    max_segments: 5               # solve_cycle runs per log
    allow_failed_fits: false      # refuse servo/geartrain files whose fit did not succeed
    commanded_amplitude_rad: null # servo command of the model; null: the measured amplitude
    cycle: {}                     # overrides of vehicle.cycle for solve_cycle (e.g. structure: rigid)
    # The flown wing's parameters: its bench fit results/params/wing/<wing>.json when it exists
    # (every segment a prediction); else, when enabled, GJ_Nm2 fitted jointly to the lift and pack
    # current of the first `segments` cruise segments of each of the wing's flight logs (rule
    # flight_calibrate_wing_<wing>, the same file path with basis flight_calibrated, which the
    # trade space reads too), those segments then marked `calibration` and left out of the
    # validation; else the config values (wing_not_identified).
    calibration:
      enabled: true
      segments: 1
      GJ_bounds_Nm2: [0.01, 1.0]
      xatol_rel: 0.002            # on log(GJ)
      max_evaluations: 25
    # Predicted band of each prediction segment (docs/flight-validation.md, "Predicted band"):
    # `draws` seeded draws (seed and method of config `uncertainty`) of the servo, geartrain and
    # flown-wing parameters through the coupled model at the segment's measured conditions;
    # mean, std and the central `level` band of lift, pack current, power and plunge amplitude,
    # and whether the measurement lies inside it. 32 draws x 2 segments: about 6 s CPU per log.
    band:
      enabled: true
      draws: 32
      level: 0.90
    # Verdict of each prediction segment: |predicted - measured| / measured within these.
    tolerance:
      lift_rel: 0.10              # lift from climb and weight
      current_rel: 0.10           # mean pack current
      plunge_amplitude_rel: 0.10  # half peak-to-peak plunge angle
