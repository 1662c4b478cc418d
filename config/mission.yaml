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
  dt_s: 2.0                     # battery step: 8-16 cycles at 4-8 Hz (docs/equations.md section 9:
                                # 1-10 flapping cycles at the low end); tau_b of the fit is ~25 s
  step:                         # adaptive step: dt_s is the longest (simulation/mission.py)
    max_dV_frac: 0.002          # |dV| <= 0.2 % of V per step: the bandwidth-limited lift moves
                                # up to ~4x the voltage's relative change, so < 1 % per step at an
                                # unchanged active set (invariant 3, docs/mission.md)
    min_dt_s: 0.1               # floor: the current's change since the last step moves V by an
                                # amount no step length removes (at a trim change)
    max_dL_frac: 0.005          # half the invariant's 1 %: where the last step's lift moved
                                # faster than 2.5x the voltage, the voltage bound tightens to
                                # 0.5 % / that ratio (a margin for its change over one step)
  max_time_s: 7200.0
  path: fast                    # fast (surrogate) | direct (cycle solved for every trim point)

  # ---- continuous trim (docs/equations.md section 8.3; docs/model-forms.md section 5) ----
  # max_lift: max L - W s.t. |T - D| <= thrust_tol_N; endurance: min power s.t. L = W, T = D;
  # both: St in strouhal_bounds on the achieved amplitude, actuator margin >= 0, converged cycle.
  # Every bound is wide enough that it is not the active limit at full charge (docs/mission.md,
  # "Bounds"): the servo bandwidth, the Strouhal band, steady flight or the 50 deg stroke is.
  strouhal_bounds: [0.3, 0.4]   # on the achieved amplitude [Roberts2019, eq. 30]
  thrust_tol_N: 1.0e-3          # steady level flight |T - D| (and |L - W| for endurance)
  trim:
    airspeed_m_s: {lo: 3.0, hi: 12.0}       # the T = D roots of the admissible trims lie inside
    body_angle_rad: {lo: 0.1, hi: 0.5}      # 0.35 rad in the flight test [Roberts2019]; the trims
                                            # lie at 0.30-0.37 rad, never at the bound (docs/mission.md)
    flap_frequency_Hz: {lo: 2.0, hi: 8.0}   # hi: the commanded rate 2 pi f A at the 50 deg
                                            # stroke exceeds the servo's free speed at full charge;
                                            # lo: below every full-charge trim (the lowest, wing
                                            # D 400 mAh endurance, 2.6 Hz: stroke + St floor +
                                            # L = W active; docs/mission.md, "Bounds")
    amplitude_rad: {lo: 0.2, hi: 0.436}     # hi: the 50 deg stroke of the mechanism [Roberts2019]
    tail_angle_rad: {value: 0.0}
    mean_angle_rad: {value: 0.0}
    search:                                 # coarse multi-start, then SLSQP (simulation/trim.py)
      starts: {body_angle_rad: 5, flap_frequency_Hz: 4, amplitude_rad: 3}   # 5 body angles: on
                                            # the surrogate's Strouhal scan 3 gave too few roots
                                            # (docs/mission.md, "Trim")
      airspeed_scan: 10
      n_starts: 1

  # ---- fast path: surrogate over the trim box (simulation/surrogate.py) ----
  surrogate:
    # airspeed_axis: strouhal: the grid's first axis is the commanded Strouhal number
    # St_c = f 2R cos(phi_mean) sin(A) / U over strouhal_domain (a node's airspeed follows from it
    # and the wing's semispan); every admissible trim has St_c = St (an unsaturated cycle reaches
    # its command) in strouhal_bounds, so the domain is the band with a margin for the trim's
    # iterates (outside it the surrogate admits nothing; the margin has a smooth domain term). The frequency dependence left
    # at fixed St_c is the wing's structural response and the servo: smooth, few nodes needed.
    # cubic needs >= 4 nodes per axis (docs/mission.md, "Stated error": the nodes chosen by
    # measurement, benchmarks/bench_vehicle.py --box config prints the error and the table cost)
    airspeed_axis: strouhal
    strouhal_domain: [0.25, 0.42] # the sensitivity's Strouhal floor sweep reaches 0.26
    nodes: {strouhal: 4, body_angle_rad: 6, flap_frequency_Hz: 6, amplitude_rad: 5}
    frequency_power: 0.5        # frequency nodes uniform in sqrt(f): 2, 2.88, 3.92, 5.12, 6.48,
                                # 8 Hz (closer at low f, where the lift has most structure: wing
                                # D's trims at 2.6-2.9 Hz; 1 = uniform, 0 = geometric; docs/mission.md)
    method: cubic               # cubic | linear tensor-product interpolation of the node values
    # within_bandwidth: the trim admits only commands the servo follows at the pack voltage
    # (V >= V_sat(x)); each node is one exact unsaturated cycle, solved at reference_factor x the
    # full-charge voltage, and the admissible set shrinks as the pack sags (docs/mission.md).
    # saturating: saturated cycles admitted, voltage nodes below each V_sat (voltage_step_V).
    command: within_bandwidth
    reference_factor: 2.0
    voltage_step_V: 0.3         # node spacing below each grid point's saturation voltage
    verify: true                # direct solve of the trimmed point at each accepted trim change
    verify_move: 0.05           # ... i.e. a move of > 5 % of a range, or a new active set
    correct: true               # a verification beyond the stated error re-trims on the surrogate
                                # shifted to the exact values there (docs/mission.md,
                                # "Verification"): on the shipped run 2 wing D cases

  # ---- trims tabulated over the voltage (simulation/trimtable.py) ----
  # The trade space trims at voltage nodes from the full-charge open-circuit voltage to below the
  # cutoff and interpolates between them: one max_lift curve per wing (its argmax does not depend
  # on the weight), one endurance curve per capacity. 0.05 V: about 50 nodes per curve; the
  # interpolated trim is verified by a direct solve at each accepted trim change (docs/mission.md).
  trim_curve:
    voltage_step_V: 0.05
    verify_move: 0.25           # missions on the curves: direct solve at each new active set and
                                # at a move of > 25 % of a range (surrogate.verify_move: 5 % for
                                # trims solved at every step); each costs one cycle solve

  # Overrides of config/vehicle.yaml's vehicle.cycle for the mission and trade space (speed):
  # 8 strips x 32 steps change lift and current by < 1 % against 16 x 64 (bench_vehicle.py prints it)
  # at the trims; the max net lift moves by 0.9-2.0 % at 64 steps (C, D), the times by <= 0.5 %
  # (benchmarks/bench_cycle_steps.py; docs/mission.md, "Cycle resolution of the trade space").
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

  # ---- Fig. 13: lift vs Strouhal target, wing C, full battery [Roberts2019] ----
  strouhal_sweep:
    wing: C
    capacity_mAh: 850
    targets: {lo: 0.30, hi: 0.40, n: 41}   # continuous sweep: the trim is solved at each target

  # ---- Fig. 14: spar bending over span and cycle for two stiffnesses [Roberts2019, sec. Discussion] ----
  bending:
    wing: C
    capacity_mAh: 850
    strouhal: 0.32
    stiffness_factors: [1.0, 0.1]   # material EI and EI/10 ("section modulus" / 10)

  # ---- one-at-a-time sensitivity of the published comparison (validation/sensitivity.py) ----
  # The mechanism of every >10 % difference from [Roberts2019]: each parameter changed alone over
  # its stated uncertainty (not toward the paper), on the trade space's fast path. Factors
  # multiply the fitted/configured value; strouhal_floor and gk_k2 are absolute values.
  sensitivity:
    sweeps:
      battery_k_m: [0.5, 1.5]         # pack mass law slope 0.055 g/mAh +-50 %
      frame_weight: [0.8, 1.2]        # empty weight without wings +-20 %
      battery_r0: [0.5, 4.0]          # fitted r0 of one pack; other packs' resistance unknown
      strouhal_floor: [0.26, 0.28, 0.32]
      GJ: [0.25, 0.5, 2.0]            # identified GJ x0.25..x2
      gk_k2: [1.0, 3.0, 5.0]          # over its 1-5 range (docs/equations.md section 5.3)
    lift_wings: [A, B, C]             # wings whose net lift / capacity rows are swept
    endurance_wings: [B, C]           # max endurance and its capacity (a hill climb over the capacities)
    dropoff_wing: B
    dropoff_capacities_mAh: [800, 900]
    # the trade space's own 0.05 V trim nodes, so each sweep's baseline is the trade space's number
    # (at 0.2 V nodes the endurance near the weight margin moved by up to 19 %: wing B 1224 s
    # against 1506 s, and the capacity of max endurance with it)
    curve_step_V: 0.05                # max_lift trims over the voltage
    endurance_step_V: 0.05            # endurance trims (a multiple of curve_step_V)
    start_s: 10.0                     # net-lift missions truncated: the net lift is largest at the start
    strouhal_targets: {lo: 0.26, hi: 0.40, n: 8}
