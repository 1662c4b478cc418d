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

# Fit options per model (schemas/fit_<model>.json).
fit:
  servo: {}
  geartrain: {}
  battery: {}
  driveline: {}
