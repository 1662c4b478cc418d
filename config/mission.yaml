# Robo Raven II mission, trim and trade space. Validated by
# src/fwav_ident/schemas/config_mission.json. SI units (rad, m/s, Hz, V, s, kg); capacities in mAh.
# The wings, body weight, tail and cycle-solver options live in config/vehicle.yaml (vehicle:).
# Reasoning and sources: docs/mission.md.

mission:
  # ---- battery ----
  cells_series: 2               # used when results/params/battery.json has no n_s constant
  cutoff_V_per_cell: 3.0        # "threshold of usefulness", [Roberts2019, secs. Discussion, Validation, Fig. 15]
  initial_soc: 1.0
  # Pack mass m_b = m_0 + k_m * Q_mAh (models/battery_mass.py; docs/equations.md section 3.5, MEMORY range
  # 0.05-0.06 g/mAh for commercial 2S LiPo packs): middle of the range, not tuned to [Roberts2019].
  battery_mass:
    m_0_kg: 0.002
    k_m_kg_per_mAh: 5.5e-5

  # ---- mission stepping (docs/equations.md section 9) ----
  dt_s: 2.0                     # battery step: 10 cycles at 5 Hz, 6 at 3 Hz (docs/equations.md section 9:
                                # 1-10 flapping cycles); tau_b of the fit is ~25 s
  max_time_s: 7200.0
  path: fast                    # fast (voltage table) | direct (cycle in every step and trim)
  voltage_step_V: 0.3           # fast path: node spacing below each point's saturation voltage
  search: exhaustive            # every lattice point each step (global, history independent) | compass
  warm_start: false             # compass only: start from the previous trim
  n_starts: 3                   # compass only: coarse-grid starts

  # ---- trim (docs/equations.md section 8.3; docs/model-forms.md section 5): lattice lo + k (hi-lo)/((coarse-1) 2^refine) ----
  strouhal_bounds: [0.3, 0.4]   # on the achieved amplitude, [Roberts2019, sec. Aeroelastic model]
  require_thrust: true          # mean wing thrust >= tail + body drag (steady level flight)
  trim:
    airspeed_m_s: {lo: 3.0, hi: 8.0, coarse: 6, refine: 1}        # 0.5 m/s lattice
    body_angle_rad: {lo: 0.2, hi: 0.5, coarse: 3, refine: 0}      # flight test 0.35 rad, [Roberts2019, sec. Validation]
    tail_angle_rad: {value: 0.0}
    flap_frequency_Hz: {lo: 3.0, hi: 5.0, coarse: 3, refine: 1}   # 0.5 Hz lattice; 4 Hz tests
    amplitude_rad: {lo: 0.35, hi: 0.436, coarse: 2, refine: 0}    # stroke <= 50 deg, [Roberts2019, sec. Results]
    mean_angle_rad: {value: 0.0}

  # Overrides of config/vehicle.yaml's vehicle.cycle for the mission and trade space (speed):
  # 8 strips x 32 steps change lift and current by < 1 % against 16 x 64 (bench_vehicle.py prints it).
  cycle_overrides:
    n_strips: 8
    n_steps: 32
    tolerance: 1.0e-3
    max_iter: 60                # saturated cycles need 20-40 iterations; 40 left some unconverged
    anderson_depth: 10          # fewer unconverged saturated cycles than the default 5

  # ---- trade space ([Roberts2019, sec. Results]; one Snakemake job per case) ----
  tradespace:
    wings: [A, B, C, D]
    capacities_mAh: [400, 500, 600, 700, 800, 900, 1000, 1100, 1200, 1300, 1400, 1500, 1600, 1700, 1800]
    objectives: [max_lift, endurance]

  # ---- bench mode (docs/model-forms.md section 5): stationary flapping, dry-ice test of [Roberts2019, sec. Validation] ----
  bench:
    wing: C
    capacities_mAh: [800, 850, 900]
    flap_frequency_Hz: 4.0      # the flight-test frequency, [Roberts2019, sec. Validation] (bench command not printed)
    amplitude_rad: 0.436        # 50 deg stroke, [Roberts2019, sec. Results]
    mean_angle_rad: 0.0
    structure: rigid            # fd converges but feathers ~80 deg at the tip (docs/vehicle-model.md)

  # ---- Fig. 13: lift vs Strouhal trim, wing C, full battery [Roberts2019, sec. Results] ----
  strouhal_sweep:
    wing: C
    capacity_mAh: 850
    targets: [0.30, 0.31, 0.32, 0.33, 0.34, 0.35, 0.36, 0.37, 0.38, 0.39, 0.40]
    half_width: 0.005

  # ---- Fig. 14: spar bending over span and cycle for two stiffnesses [Roberts2019, sec. Discussion] ----
  bending:
    wing: C
    capacity_mAh: 850
    strouhal: 0.32
    stiffness_factors: [1.0, 0.1]   # material EI and EI/10 ("section modulus" / 10)
