# fwav-ident main configuration. Validated against src/fwav_ident/schemas/config.json before
# anything runs: a misspelt key is an error, not silently ignored.
# Stage configurations live beside it (vehicle.yaml, mission.yaml, driveline.yaml, flight.yaml).

# Fail the run when any log is rejected (default: rejected logs are reported and skipped).
strict: false

# Allow downstream models to use a parameter file whose fit did not converge.
allow_failed_fits: false

# Which fitted group feeds the downstream models (results/params/<model>.json).
# Synthetic example groups start with "example-" so they never pool with a lab's real logs.
models:
  servo: example-futaba-s9352hv
  geartrain: example-futaba-s9352hv
  battery: example-turnigy-2s-370
  # Vehicle wings whose file results/params/wing/<wing>.json the vehicle model reads: fitted
  # from the wing_bench logs of that wing.name, else (no bench logs) calibrated on the cruise
  # segments of the flight logs that flew it (flight_calibrated, config/flight.yaml); a wing not
  # listed, or with neither, keeps its config/vehicle.yaml values (wing_not_identified).
  wing: [A, B, C, D]

# Alternative model forms fitted beside the default one (written as <group>.<form>.json).
alternative_forms:
  servo: [linear-bandwidth-i0v]
  battery: [kibam, two-rc]
  driveline: [quadratic-damping-motor]

# Shared rig constants, deep-merged under every sidecar of the kind (the sidecar wins).
defaults:
  dynamometer: {}
  geartrain_sweep: {}
  driveline_sweep:
    air: {density_kg_m3: 1.225}
  discharge:
    battery: {initial_soc: 1.0, cutoff_V_per_cell: 3.0}
  flight: {}
  wing_bench: {}

# Parameter uncertainty (docs/uncertainty.md; schema schemas/config_uncertainty.json): the seed
# and design of the draws of the joint parameter distribution, and the leave-one-log-out refits
# (warm-started from each group's joint fit, capped at max_nfev solver evaluations each; the
# costly wing fits refit by one Gauss-Newton step from the Fisher check's Jacobian instead).
uncertainty:
  seed: 20190101
  method: sobol
  n_draws: 64
  heldout: {enabled: true, wing: true, max_nfev: 6, linearised: [wing]}
  # Sampled propagation through the vehicle model's fast path (docs/uncertainty.md,
  # "Propagation"): draws_wing wing draws (a cycle table each, one Snakemake job per wing x wing
  # draw) x draws_servo servo-and-geartrain draws (the table re-derived without cycle solves, trim
  # curves each) x draws_battery battery draws (missions only). wing_with_servo (needs
  # draws_wing: 0) draws the wing together with each servo-and-geartrain draw, its table the
  # first-order expansion of the trade space's table and the wing's step tables (rule
  # uncertainty_wing_steps, one standard deviation per wing parameter): M = draws_servo
  # wing-and-servo draws x K battery draws, no cycle solve per draw. The shipped run:
  # M x K = 8 x 8 = n_draws of every case of the trade space (4 jobs, one per wing;
  # benchmarks/bench_uncertainty.py --full times it). 8 x 8 rather than 16 x 4: a
  # wing-and-servo draw costs its table expansion and trim curves, a battery draw only its
  # missions (marched together on those curves), so the design with fewer outer draws is the
  # cheaper one for the same N (docs/uncertainty.md, "Cost").
  propagation:
    enabled: true
    draws_wing: 0
    wing_with_servo: true
    draws_servo: 8
    draws_battery: 8
    bootstrap: 999
  # The wing's step tables, shared by the propagation's expansion and the attribution's forward
  # differences (step in standard deviations of each wing parameter). 4 rather than 1: on the
  # shipped fits (relative sd 0.2-0.5 %) a 1-sd step's difference is near the cycle solver's
  # convergence tolerance, and the expansion's largest error 2.7x larger (docs/uncertainty.md).
  wing_steps: {step_sd: 4.0}
  # Variance attribution (grouped Sobol' indices of a linearised surrogate of one case per wing,
  # docs/uncertainty.md section 5): 12 trim curves per wing on the trade space's table and the
  # wing's step tables, no cycle table of its own (benchmarks/bench_uncertainty.py --attribution
  # prints its cost).
  attribution:
    enabled: true
    capacity_mAh: 900
    n_base: 1024

# Fit options per model (schemas/fit_<model>.json).
fit:
  servo: {}
  geartrain: {}
  battery: {}
  driveline: {}

# Ingest limits (docs/qc-codes.md, "Limits"). A sample outside its column's plausible range, or a
# log with fewer samples or a shorter duration than its kind's minimum, rejects the log at ingest
# (codes implausible_value, too_short), so no downstream stage meets it.
qc:
  read_budget_s: 600            # per-file wall-time budget of a reader (read_timeout)
  # Fewest samples per kind: more than the parameters of any per-run fit of the kind (the
  # battery and servo forms have at most 7, docs/model-forms.md) with margin; for flight the
  # signal with the most samples counts.
  min_samples: {dynamometer: 20, geartrain_sweep: 20, driveline_sweep: 20, discharge: 20,
                flight: 20}
  # Shortest duration per kind [s]: two periods of the slowest 1 Hz geartrain sweep
  # [Roberts2019, Fig. 10]; one dwell of a drive-line sweep; a discharge covering at least a few
  # time constants of the fastest RC branch (docs/model-forms.md section 4); one second of
  # flight (four flapping cycles at 4 Hz [Roberts2019]).
  min_duration_s: {dynamometer: 0.5, geartrain_sweep: 2.0, driveline_sweep: 1.0, discharge: 10.0,
                   flight: 1.0}
  # Plausible range [min, max] of every canonical column, in its canonical unit. Sources:
  # voltage: packs up to 12 cells at 4.35 V (52 V), either sign on a bench (the drive-line rig
  # drives its motor with a bipolar voltage; a discharge or flight log's pack is positive); current: hobby
  # packs and bench supplies stay under 200 A; torque: micro servos stall below 5 N m (Futaba
  # S9352HV: 1.0 N m), bounds 50 N m;
  # speed: servo outputs turn below 100 rad/s, bounds 2000 rad/s; angle: unwrapped multi-turn
  # encoders, 1e+4 rad (1600 turns); temperature: lab -60..200 degC; drive frequency: the flapping
  # drives of [ISMA2018] run below 100 Hz, bounds 2000 Hz; time: +-1e+10 s (Unix seconds until the
  # year 2286); flight attitude angles within +-50 rad (unwrapped heading), altitude -1 km..20 km,
  # speeds below 200 m/s, plunge within +-10 rad.
  plausible:
    dynamometer: &bench {time_s: [-1.0e+10, 1.0e+10], voltage_V: [-60, 60], current_A: [-200, 200],
                         torque_Nm: [-50, 50], speed_rad_s: [-2000, 2000],
                         angle_rad: [-1.0e+4, 1.0e+4],
                         encoder_count: [-1.0e+12, 1.0e+12], temperature_C: [-60, 200],
                         drive_frequency_Hz: [0, 2000], saturated: [0, 1]}
    geartrain_sweep: *bench
    driveline_sweep: *bench
    # discharge: the bench ranges, but a pack's terminal voltage is never negative while it is
    # discharged (a discharge test ends at its cut-off, 3 V per cell, config/mission.yaml; below
    # 0 V the leads are swapped or the column is not the pack voltage), so [0, 60] V.
    discharge: {<<: *bench, voltage_V: [0, 60]}
    flight: {time_s: [-1.0e+10, 1.0e+10], voltage_V: [-1, 60], current_A: [-200, 200],
             roll_rad: [-50, 50], pitch_rad: [-50, 50], yaw_rad: [-50, 50], heading_rad: [-50, 50],
             altitude_m: [-1000, 20000], airspeed_m_s: [-200, 200], climb_m_s: [-200, 200],
             plunge_left_rad: [-10, 10], plunge_right_rad: [-10, 10]}

# The validation report (reports/validation/index.html). Its summary compares every prediction
# with a measurement or a published number and calls it pass or fail against these tolerances
# (docs/report.md, "Summary checks"); the drive-line claims use driveline.claim_tolerance.
report:
  tolerances:
    battery_time_to_cutoff_pct: 5.0   # |model - measured| time to the cutoff, per discharge log [%]
    flight_lift_rel: 0.10             # |predicted - estimated| / estimated lift, per segment [-]
    published_ratio_rel: 0.10         # |ours / paper - 1| of predicted published numbers [-]
