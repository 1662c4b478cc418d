# Robo Raven II vehicle model: wings A-D, tail, body, aerodynamic constants and cycle
# solver options. Validated by src/fwav_ident/schemas/config_vehicle.json. SI units (rad, m, kg, N).
# [Roberts2019]'s Table 1 (wing design parameters) and Appendix 2 were NOT recovered
# (docs/equations.md section 10): every wing number below is a documented physical choice, not a fit
# to the paper's results. Reasoning and sources: docs/vehicle-model.md, section "Wings A-D".

vehicle:
  # ---- wings A-D: geometrically similar family (same aspect ratio and taper), growing A -> D ----
  # Span: Robo Raven span ~1.1-1.2 m (docs/equations.md section 8.2, MEMORY); wing C (used in the flight tests,
  # [Roberts2019, secs. Results, Validation]) gets b = 1.12 m, the others step 0.05 m in semispan ([Roberts2019, sec. Results]: "four wings of
  # increasing size"). Chord: raven-like aspect ratio b^2/S = 5.5 with taper 0.57 (tip/root), so
  # c_root = 0.464 R and c_tip = 0.264 R. This also makes the flight-test point (4 Hz, 5 m/s,
  # St 0.32-0.40, docs/equations.md section 8.2) need a stroke of 40-52 deg, as [Roberts2019, sec. Results] says (< 50 deg).
  # Mass: membrane + stiffeners 0.05 kg/m^2 (25 um Mylar is 0.035 kg/m^2, plus tape and battens)
  # plus a 3 mm solid carbon leading-edge rod, 0.011 kg/m (7.07e-6 m^2 x 1550 kg/m^3).
  # EI: that rod, E = 120 GPa (pultruded CFRP), I = pi d^4/64 = 3.98e-12 m^4 -> 0.477 N m^2; the
  # same rod in every wing (same construction, [Roberts2019] reference 42 "carbon fiber stiffeners").
  # GJ: rod torsion G J = 4.5 GPa x pi d^4/32 = 0.036 N m^2, +40 % for the membrane and battens
  # -> 0.05 N m^2 (the compliant wing twists passively, [Roberts2019] reference 30).
  # Elastic axis at the leading-edge spar; section mass centre 0.25 c aft of it (half the mass
  # is the rod at the leading edge, half the membrane centred at c/2); radius of gyration about
  # the spar 0.41 c (membrane plate c^2/3 on half the mass). Kelvin-Voigt 1 ms gives ~3 %
  # damping of the first bending mode (~9 Hz for wing C). Tension 0.1 N [Roberts2019, sec. Discussion].
  wings:
    A:
      semispan_m: 0.46
      root_chord_m: 0.2134
      tip_chord_m: 0.1214
      mass_kg: 0.00891        # 0.05 x 0.0770 m^2 + 0.011 x 0.46 m
      EI_root_Nm2: 0.477
      GJ_Nm2: 0.05
      tension_N: 0.1
      elastic_axis_frac: 0.0
      cg_offset_frac: 0.25
      gyration_frac: 0.41
      kelvin_voigt_s: 0.001
      rigging_angle_rad: 0.0
      hub_inertia_kgm2: 2.0e-6   # servo horn + root fitting, ~5 g at 20 mm
    B:
      semispan_m: 0.51
      root_chord_m: 0.2366
      tip_chord_m: 0.1346
      mass_kg: 0.01034        # 0.05 x 0.0947 m^2 + 0.011 x 0.51 m
      EI_root_Nm2: 0.477
      GJ_Nm2: 0.05
      tension_N: 0.1
      elastic_axis_frac: 0.0
      cg_offset_frac: 0.25
      gyration_frac: 0.41
      kelvin_voigt_s: 0.001
      rigging_angle_rad: 0.0
      hub_inertia_kgm2: 2.0e-6
    C:
      semispan_m: 0.56
      root_chord_m: 0.2598
      tip_chord_m: 0.1478
      mass_kg: 0.01187        # 0.05 x 0.1141 m^2 + 0.011 x 0.56 m  (flight-test wing)
      EI_root_Nm2: 0.477
      GJ_Nm2: 0.05
      tension_N: 0.1
      elastic_axis_frac: 0.0
      cg_offset_frac: 0.25
      gyration_frac: 0.41
      kelvin_voigt_s: 0.001
      rigging_angle_rad: 0.0
      hub_inertia_kgm2: 2.0e-6
    D:
      semispan_m: 0.61
      root_chord_m: 0.2830
      tip_chord_m: 0.1610
      mass_kg: 0.01348        # 0.05 x 0.1354 m^2 + 0.011 x 0.61 m
      EI_root_Nm2: 0.477
      GJ_Nm2: 0.05
      tension_N: 0.1
      elastic_axis_frac: 0.0
      cg_offset_frac: 0.25
      gyration_frac: 0.41
      kelvin_voigt_s: 0.001
      rigging_angle_rad: 0.0
      hub_inertia_kgm2: 2.0e-6

  # ---- body: [Roberts2019, sec. Results] "wing C has a baseline weight of 2.65 N, which includes all flight systems
  # with no added mass". Read as: airframe, two servos, electronics and the pair of wings C,
  # WITHOUT the battery (the trade space adds the modelled battery, [Roberts2019, sec. Results] "vehicle weight
  # including the modeled battery capacity"). Check: wing B at 1.3 Ah weighs 3.602 N (docs/equations.md
  # D7) = 2.65 N + ~0.95 N of battery, a plausible 2S 1300 mAh pack. Other wings: replace the
  # two wing-C masses by their own (wing.empty_weight_N).
  body:
    baseline_weight_N: 2.65
    baseline_wing: C
    drag_area_m2: 0.002       # C_D S of fuselage, servos, electronics: ~0.05 x 0.04 m frontal, C_D ~1
    gravity_m_s2: 9.80665

  # ---- tail: inclined flat plate ([Roberts2019, eq. 17], docs/equations.md section 5.4); Robo Raven's tail is a
  # membrane plate about 0.3 m x 0.15 m (MEMORY of published photographs; not from Table 1).
  tail:
    area_m2: 0.045
    cf: 0.01                  # friction on the plate, (C_d)_f at Re ~ 1e5
    model: crossflow          # C_N = (C_d)_cf sin a |sin a|; or "rayleigh"

  # ---- aerodynamics (docs/equations.md section 10 table; docs/model-forms.md section 5) ----
  aero:
    rho_kg_m3: 1.225          # ISA sea level
    nu_m2_s: 1.5e-5
    alpha0_rad: 0.008727      # 0.5 deg, VERIFIED-IMPL default
    eta_s: 0.98               # leading-edge suction efficiency, VERIFIED-IMPL default (unverified)
    cm_ac: -0.025             # |C_mac| default, nose-down for positive camber (our nose-up + sign)
    cd_crossflow: 1.98        # flat-plate cross-flow drag (tail)
    lift_slope_per_rad: 6.283185307179586   # C_La = 2 pi (AR factor is inside alpha')
    gk_a1_per_rad: 20.0       # Goman-Khrabrov stall steepness (Jategaonkar example)
    gk_alpha_star_rad: 0.349066   # 20 deg (Jategaonkar example)
    gk_k1: 3.0                # tau1 = k1 c/V, middle-low of the 2-8 range (docs/equations.md section 5.3)
    gk_k2: 1.0                # tau2 = k2 c/V, low end of 1-5: the 5 c/V aircraft example would
                              # delay stall by ~a whole flapping period at 4 Hz, 5 m/s
    cp_k0: 0.25               # x_cp/c = K0 + K1 (1-x) + K2 sin(pi x^2): quarter chord attached,
    cp_k1: 0.2                # 0.45 c fully separated (flat plate post stall)
    cp_k2: 0.0

  # ---- one flapping cycle (models/cycle.py) ----
  cycle:
    structure: fd             # rigid | fd | bvp
    n_strips: 16
    n_steps: 64
    tolerance: 1.0e-3          # relative change of mean lift, thrust, |torque|, amplitude per iteration
    max_iter: 100
    relaxation: 1.0
    relaxation_structure: 1.0
    drive: servo              # servo | crank-rocker
    mode: flight              # flight | bench
    min_amplitude_ratio: 0.5
    n_servos: 2
    bvp_tol: 1.0e-6
    stroke_limit_rad: 1.2     # mechanical end stops of the servo horn (~70 deg)
    acceleration: anderson    # anderson | relaxation (fixed-point acceleration, servo drive, rigid/fd)
    anderson_depth: 5
    march_inertia_factor: 1.0 # preconditioner of the servo march (does not change the answer)
    pitch_break_preconditioner: false   # experimental stiffer torsion preconditioner (slower)
