"""One converged flapping cycle of the Robo Raven II wing pair, coupled to the servo bandwidth.

The periodic problem (airspeed, body angle, frequency, commanded amplitude, supply voltage) is
solved as a fixed point over the whole cycle, vectorised over strips and cycle phase:

1. kinematics of the achieved stroke ``phi(t)`` (starts as the commanded sinusoid, eq. 25);
2. strip aerodynamics with the Goman–Khrabrov state in periodic steady state (eqs. 9–23);
3. wing deformation from the loads (``structure``: ``"rigid"``, ``"fd"`` or ``"bvp"``, eq. 24);
4. required servo torque (aero hinge moment + wing inertia, eq. 26) and speed limit at the
   present voltage (eqs. 1, 27); the velocity-saturated servo (eq. 28, ``drive="servo"``) cuts
   the amplitude, the crank-rocker (eq. 29, ``drive="crank-rocker"``) the phase step;
5. repeat until stroke, deformation and mean lift change less than ``tolerance``.

Outputs and sign conventions are documented on :class:`CycleResult` and in
docs/vehicle-model.md.

References
----------
[Roberts2019, eqs. 9–30] and Fig. 1 [Roberts2019, sec. Aeroelastic model]; docs/equations.md sections 5–8; docs/model-forms.md sections 2, 5.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from fwav_ident.exceptions import ConfigError
from fwav_ident.models import aero, kinematics, structure
from fwav_ident.models.geartrain import acceleration_power
from fwav_ident.models.servo import (
    available_torque,
    free_speed,
    max_speed,
    stall_torque,
    supply_current,
)
from fwav_ident.models.wing import Wing

#: Aerodynamic constants (docs/equations.md section 10; config/vehicle.yaml ``vehicle.aero``).
DEFAULT_AERO: dict[str, float] = {
    "rho_kg_m3": 1.225, "nu_m2_s": 1.5e-5, "alpha0_rad": np.deg2rad(0.5), "eta_s": 0.98,
    "cm_ac": -0.025, "cd_crossflow": 1.98, "lift_slope_per_rad": 2.0 * np.pi,
    "gk_a1_per_rad": 20.0, "gk_alpha_star_rad": np.deg2rad(20.0), "gk_k1": 3.0, "gk_k2": 1.0,
    "cp_k0": 0.25, "cp_k1": 0.2, "cp_k2": 0.0,
}
#: Tail and body (config/vehicle.yaml ``vehicle.tail`` / ``vehicle.body``).
DEFAULT_TAIL: dict[str, float | str] = {"area_m2": 0.045, "cf": 0.01, "model": "crossflow"}
DEFAULT_BODY: dict[str, float] = {"drag_area_m2": 0.002}
#: Solver options (config/vehicle.yaml ``vehicle.cycle``).
DEFAULT_OPTIONS: dict = {
    "structure": "fd", "n_strips": 16, "n_steps": 64, "tolerance": 1e-3, "max_iter": 100,
    "relaxation": 1.0, "relaxation_structure": 1.0, "drive": "servo", "mode": "flight", "min_amplitude_ratio": 0.5,
    "n_servos": 2, "bvp_tol": 1e-6, "stroke_limit_rad": 1.2,
    "march_inertia_factor": 1.0, "acceleration": "anderson", "anderson_depth": 5,
    "pitch_break_preconditioner": False,
}


@dataclass(frozen=True)
class CycleInput:
    """Operating point of one flapping cycle.

    Attributes
    ----------
    airspeed_m_s : float
        Flight speed ``U`` (ignored in bench mode). [m/s]
    body_angle_rad : float
        Pitch of the flapping axis (body) relative to the flight velocity, ``theta_a``. [rad]
    flap_frequency_Hz : float
        Commanded flapping frequency. [Hz]
    amplitude_rad : float
        Commanded half-amplitude ``Phi``. [rad]
    voltage_V : float
        Servo supply voltage (the pack terminal voltage). [V]
    mean_angle_rad : float
        Mean flap angle ``phi_mean`` (positive up). [rad]
    tail_angle_rad : float
        Tail incidence relative to the body; the tail sees ``body + tail`` angle. [rad]
    phase_rad : float
        Phase of the stroke, ``phi = phi_mean + Phi sin(2 pi f t + phase)``; used by
        ``drive="prescribed"`` only (the measured plunge of a bench dwell). [rad]
    """

    airspeed_m_s: float
    body_angle_rad: float
    flap_frequency_Hz: float
    amplitude_rad: float
    voltage_V: float
    mean_angle_rad: float = 0.0
    tail_angle_rad: float = 0.0
    phase_rad: float = 0.0


@dataclass
class CycleResult:
    """Converged cycle. Means are over one achieved period; arrays are over that period.

    Forces (both wings + tail, earth axes with the flight velocity along -x):

    - ``lift_N``: mean vertical force, both wings (``2 int cos(phi) dL``) **plus tail lift**. [N]
    - ``thrust_N``: mean wing thrust, both wings (``2 int dT``), already net of the wings' own
      profile drag (inside ``F_x``). Tail and body drag are **not** subtracted. [N]
    - ``drag_N``: tail drag + body parasite drag (positive aft). [N]
    - ``net_thrust_N = thrust_N - drag_N`` (positive: the vehicle accelerates). [N]

    Drive (per servo unless "pack"):

    - ``torque_Nm``: required servo output torque per wing over the cycle, positive
      accelerating the wing upward (``phi`` increasing). [N m]
    - ``current_A``: **pack** current over the cycle, ``n_servos * (i0 + |tau|/k_tau +
      P_acc/V)``. [A]
    - ``mean_current_A``, ``mean_power_W = V * mean_current_A``. [A], [W]
    - ``acceleration_power_W``: geartrain acceleration power ``P_acc`` per servo over the cycle;
      ``current_A - n_servos * P_acc/V`` is the voltage-independent part of the current. [W]
    - ``feasible``: converged, no stall (``|tau| < tau_s``), the wing never on its end stops
      (``stroke_limit_rad``) and achieved amplitude at least ``min_amplitude_ratio`` of the
      command.
    - ``strouhal``: eq. (30) from the achieved amplitude and mean angle; nan in bench mode.
    """

    lift_N: float
    thrust_N: float
    drag_N: float
    achieved_amplitude_rad: float
    strouhal: float
    feasible: bool
    converged: bool
    t_s: np.ndarray
    current_A: np.ndarray
    mean_current_A: float
    mean_power_W: float
    torque_Nm: np.ndarray
    phi_rad: np.ndarray
    phi_dot_rad_s: np.ndarray
    tip_deflection_m: np.ndarray | None
    bending_m: np.ndarray | None
    net_thrust_N: float = 0.0
    lift_wings_N: float = 0.0
    lift_tail_N: float = 0.0
    achieved_frequency_Hz: float = 0.0
    achieved_mean_angle_rad: float = 0.0
    torque_available_Nm: np.ndarray | None = None
    servo_torque_Nm: np.ndarray | None = None
    lift_t_N: np.ndarray | None = None
    thrust_t_N: np.ndarray | None = None
    twist_tip_rad: np.ndarray | None = None
    bending_y_m: np.ndarray | None = None
    separation_min_fraction: float = 1.0
    saturated_fraction: float = 0.0
    mean_shaft_power_W: float = 0.0
    acceleration_power_W: np.ndarray | None = None
    iterations: int = 0
    info: dict = field(default_factory=dict)


def resolve_options(options: dict | None) -> dict:
    """Merge user options over the defaults and check them (names the bad key)."""
    opt = {**DEFAULT_OPTIONS, **{k: v for k, v in (options or {}).items()
                                 if k not in ("aero", "tail", "body")}}
    opt["aero"] = {**DEFAULT_AERO, **(options or {}).get("aero", {})}
    opt["tail"] = {**DEFAULT_TAIL, **(options or {}).get("tail", {})}
    opt["body"] = {**DEFAULT_BODY, **(options or {}).get("body", {})}
    checks = {"structure": ("rigid", "fd", "bvp"),
              "drive": ("servo", "crank-rocker", "prescribed"),
              "acceleration": ("anderson", "relaxation"),
              "mode": ("flight", "bench")}
    for key, allowed in checks.items():
        if opt[key] not in allowed:
            raise ConfigError(f"cycle option {key}={opt[key]!r}: expected one of {allowed}")
    unknown = sorted(set(opt) - set(DEFAULT_OPTIONS) - {"aero", "tail", "body"})
    if unknown:
        raise ConfigError(f"cycle options: unknown keys {unknown}; expected "
                          f"{sorted(DEFAULT_OPTIONS)} + aero, tail, body")
    return opt


def _check_input(inp: CycleInput, opt: dict) -> None:
    """Reject operating points the cycle cannot represent (names the field and value)."""
    for name in ("airspeed_m_s", "body_angle_rad", "flap_frequency_Hz", "amplitude_rad",
                 "voltage_V", "mean_angle_rad", "tail_angle_rad"):
        if not np.isfinite(getattr(inp, name)):
            raise ValueError(f"CycleInput.{name} = {getattr(inp, name)!r}: expected a finite "
                             "number")
    if inp.flap_frequency_Hz <= 0 or inp.voltage_V <= 0:
        raise ValueError(f"CycleInput: flap_frequency_Hz = {inp.flap_frequency_Hz!r} and "
                         f"voltage_V = {inp.voltage_V!r} must both be > 0")
    if opt["mode"] == "flight" and inp.airspeed_m_s <= 0:
        raise ValueError(f"CycleInput.airspeed_m_s = {inp.airspeed_m_s!r}: flight mode needs "
                         "U > 0 (use options mode='bench' for stationary flapping)")


def cycle_options_from_config(vehicle_cfg: dict, **overrides) -> dict:
    """Options for :func:`solve_cycle` from ``config/vehicle.yaml`` (``vehicle.cycle``,
    ``vehicle.aero``, ``vehicle.tail``, ``vehicle.body``), with keyword overrides."""
    cfg = vehicle_cfg.get("vehicle", vehicle_cfg)
    opt = dict(cfg.get("cycle", {}))
    opt["aero"] = {k: v for k, v in cfg.get("aero", {}).items()}
    opt["tail"] = {k: v for k, v in cfg.get("tail", {}).items() if k in DEFAULT_TAIL}
    opt["body"] = {k: v for k, v in cfg.get("body", {}).items() if k in DEFAULT_BODY}
    opt.update(overrides)
    return resolve_options(opt)


@dataclass(frozen=True)
class _Geometry:
    y: np.ndarray
    dy: float
    chord: np.ndarray
    mass: np.ndarray
    x_ea: np.ndarray
    x_theta: np.ndarray
    inertia: float
    added_inertia: float
    damping: float
    edges: np.ndarray
    reference_speed: float = 1.0
    march_factor: float = 1.0


def _geometry(wing: Wing, n_strips: int, rho: float, speed: float) -> _Geometry:
    edges = np.linspace(0.0, wing.semispan_m, n_strips + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    dy = wing.semispan_m / n_strips
    c = wing.chord(y)
    m = wing.mass_per_span(y)
    inertia = float(np.sum(m * y**2) * dy + wing.hub_inertia_kgm2)
    added = float(np.sum(0.25 * rho * np.pi * c**2 * y**2) * dy)
    ar = wing.aspect_ratio
    damping = float(np.sum(np.pi * rho * c * speed * ar / (2 + ar) * y**2) * dy)
    return _Geometry(y, dy, c, m, wing.elastic_axis_frac * c, wing.cg_offset_frac * c, inertia,
                     added, damping, edges)


def _aero_cycle(phi, phi_dot, phi_ddot, defo, geo, wing, U, theta_a, omega, dt, aer):
    """Strip loads over the cycle for the present stroke and deformation."""
    y = geo.y[None, :]
    h_dot = -(y * phi_dot[:, None] + defo["w_dot"])
    h_ddot = -(y * phi_ddot[:, None] + defo["w_ddot"])
    theta = theta_a + wing.rigging_angle_rad + defo["th"]
    common = dict(theta_a=theta_a, chord=geo.chord, airspeed=U, alpha0=aer["alpha0_rad"],
                  theta_bar=wing.rigging_angle_rad)
    flow = aero.strip_inflow(h_dot=h_dot, h_ddot=h_ddot, theta=theta, theta_dot=defo["th_dot"],
                             theta_ddot=defo["th_ddot"], omega=omega,
                             aspect_ratio=wing.aspect_ratio, elastic_axis=geo.x_ea, **common)
    a_dot = kinematics.periodic_derivative(flow["alpha_e"], dt)
    x = aero.gk_periodic(flow["alpha_e"], a_dot, flow["V_e"], geo.chord, dt,
                         aer["gk_a1_per_rad"], aer["gk_alpha_star_rad"], aer["gk_k1"],
                         aer["gk_k2"])
    f = aero.strip_forces(flow, x, h_dot=h_dot, theta=theta, theta_dot=defo["th_dot"],
                          theta_ddot=defo["th_ddot"], rho=aer["rho_kg_m3"], nu=aer["nu_m2_s"],
                          eta_s=aer["eta_s"], cm_ac=aer["cm_ac"], elastic_axis=geo.x_ea,
                          cp_k0=aer["cp_k0"], cp_k1=aer["cp_k1"], cp_k2=aer["cp_k2"],
                          lift_slope=aer["lift_slope_per_rad"], **common)
    f["x"] = x
    f["V_e"] = flow["V_e"]
    f["alpha_e"] = flow["alpha_e"]
    f["lift_t"] = 2.0 * np.sum(np.cos(phi)[:, None] * f["lift"], axis=1) * geo.dy
    f["thrust_t"] = 2.0 * np.sum(f["thrust"], axis=1) * geo.dy
    return f


def _torsion_stiffening(forces, geo, wing, U, aer):
    """Upper estimate of the torsional aero stiffness per strip beyond the attached-flow value
    the structural preconditioner carries: circulatory slope at the local speed plus the pitch
    break of the GK centre-of-pressure travel, maxima over the cycle. [N m/m per rad]"""
    c = geo.chord
    ar = wing.aspect_ratio
    fin = ar / (2.0 + ar)
    q_c = 0.5 * aer["rho_kg_m3"] * forces["V_e"] ** 2 * c
    arm = np.abs(geo.x_ea - 0.25 * c)
    k_circ = np.max(q_c * 2 * np.pi * fin * (0.5 * (1 + np.sqrt(forces["x"]))) ** 2, axis=0) * arm
    dx0 = 0.5 * aer["gk_a1_per_rad"] / np.cosh(
        aer["gk_a1_per_rad"] * (np.abs(forces["alpha_e"]) - aer["gk_alpha_star_rad"])) ** 2
    k_break = np.max(np.abs(forces["N_c"]) * aer["cp_k1"] * c * dx0, axis=0)
    u_pitch = structure.pitch_speed(U, geo.reference_speed)
    k_pre = arm * np.pi * aer["rho_kg_m3"] * c * geo.reference_speed * u_pitch * fin
    return np.maximum(k_circ + k_break - k_pre, 0.0)


def _torque(phi_ddot, defo, forces, geo):
    """Servo torque per wing: d/dt of the wing's hinge angular momentum minus the aero moment."""
    y = geo.y[None, :]
    inertial = geo.inertia * phi_ddot + np.sum(
        geo.mass * y * (defo["w_ddot"] - geo.x_theta * defo["th_ddot"]), axis=1) * geo.dy
    return inertial - np.sum(y * forces["N"], axis=1) * geo.dy


def _sane(defo, wing):
    """A structural iterate is usable: finite, twist below 90 deg, deflection below the span
    (beyond that the iteration has diverged, e.g. stall flutter of a very soft wing)."""
    w, th = defo["w"], defo["th"]
    return bool(np.all(np.isfinite(w)) and np.all(np.isfinite(th))
                and np.max(np.abs(th)) < 0.5 * np.pi and np.max(np.abs(w)) < wing.semispan_m)


def _rigid_deformation(n_t, n_s):
    z = np.zeros((n_t, n_s))
    return {k: z for k in ("w", "w_dot", "w_ddot", "th", "th_dot", "th_ddot")}


def _stroke(drive, inp, torque, phi, phi_dot, phi_ddot, geo, servo, t, dt, f_eff, n,
            stroke_limit):
    """Achieved stroke for the present torque demand (servo march, eq. 28, or crank, eq. 29;
    ``"prescribed"``: the given stroke, servo not involved).

    Returns the achieved angle over one period, the effective frequency [Hz], the servo torque
    applied and the torque available at each step [N m].
    """
    if drive == "prescribed":
        return phi, f_eff, torque, np.full(n, np.inf)
    v = float(inp.voltage_V)
    tau_s = float(stall_torque(v, servo["a0"], servo["a1"]))
    w0 = float(free_speed(v, servo["b0"], servo["b1"]))
    if drive == "servo":
        w = 2.0 * np.pi * inp.flap_frequency_Hz
        arg = w * t
        phi_c = inp.mean_angle_rad + inp.amplitude_rad * np.sin(arg)
        phi_c_d = inp.amplitude_rad * w * np.cos(arg)
        phi_c_dd = -inp.amplitude_rad * w**2 * np.sin(arg)
        j_eff = (geo.inertia + geo.added_inertia) * geo.march_factor
        load = torque - j_eff * phi_ddot
        phi, phi_dot, tau_m, avail = kinematics.servo_track(
            phi_c, phi_c_d, phi_c_dd, load, inertia=j_eff, stall_torque=tau_s, free_speed=w0,
            dt=dt, damping=geo.damping, reference_rate=(np.roll(phi, -1) - phi) / dt,
            stroke_limit=stroke_limit,
            start=(phi[0], phi_dot[0]))
        return phi, f_eff, tau_m, avail
    # crank-rocker: speed limit as a function of crank phase from the present grid
    w_lim = max_speed(torque, v, **{k: float(servo[k]) for k in ("a0", "a1", "b0", "b1")})
    psi_grid = 2.0 * np.pi * np.arange(n) / n

    def limit(psi):
        return np.interp(psi, psi_grid, w_lim, period=2.0 * np.pi)

    psi, period = kinematics.crank_rocker_track(inp.flap_frequency_Hz, inp.amplitude_rad,
                                                inp.mean_angle_rad, limit, n)
    t_nom = np.arange(psi.size) / (inp.flap_frequency_Hz * n)
    t_new = np.arange(n) * period / n
    psi_u = np.interp(t_new, t_nom, psi)
    phi = inp.mean_angle_rad + inp.amplitude_rad * np.sin(psi_u)
    return phi, 1.0 / period, torque, np.full(n, tau_s)


def solve_cycle(inp: CycleInput, wing: Wing, servo: dict, geartrain: dict,
                options: dict | None = None, initial: CycleResult | None = None) -> CycleResult:
    """Solve one converged flapping cycle (see the module docstring for the loop).

    Parameters
    ----------
    inp : CycleInput
        Operating point.
    wing : Wing
        One wing (both wings are identical and flap symmetrically).
    servo : dict
        Fitted servo parameters ``a0, a1, b0, b1, i0, k_tau`` (docs/model-forms.md section 1). Extra keys are
        ignored.
    geartrain : dict
        Fitted geartrain parameters ``p0, p1, p2`` (``p_idle`` is not used: ``i0`` carries
        the idle draw, docs/model-forms.md section 2).
    options : dict, optional
        Solver options, see :data:`DEFAULT_OPTIONS`, plus ``aero``, ``tail``, ``body``
        sub-dicts (:func:`cycle_options_from_config` builds them from config/vehicle.yaml).
    initial : CycleResult, optional
        Converged cycle of a nearby operating point (same strips and steps): its deformation
        (and, unless the stroke is prescribed, its stroke) starts the iteration (warm start).

    Returns
    -------
    CycleResult

    Notes
    -----
    The geartrain power ``P_acc(phi_ddot)`` is electrical only (no equivalent torque),
    ``P_acc/V`` adds to each servo's current.
    """
    opt = resolve_options(options)
    _check_input(inp, opt)
    aer = opt["aero"]
    bench = opt["mode"] == "bench"
    U = 0.0 if bench else float(inp.airspeed_m_s)
    n, n_s = int(opt["n_steps"]), int(opt["n_strips"])
    flap_speed = 2 * np.pi * inp.flap_frequency_Hz * abs(inp.amplitude_rad) * 0.75 * wing.semispan_m
    geo = _geometry(wing, n_s, float(aer["rho_kg_m3"]), max(U, flap_speed))
    geo = replace(geo, march_factor=float(opt["march_inertia_factor"])
                  if opt["structure"] != "rigid" else 1.0,
                  reference_speed=max(U, flap_speed, 1.0))
    f_eff = float(inp.flap_frequency_Hz)
    dt = 1.0 / (f_eff * n)
    t = np.arange(n) * dt
    phi = kinematics.commanded_angle(t + inp.phase_rad / (2 * np.pi * f_eff), f_eff,
                                     inp.amplitude_rad, inp.mean_angle_rad)
    solver = structure.make_solver(opt["structure"], wing, geo.edges, aero_constants=aer,
                                   airspeed=U, amplitude=inp.amplitude_rad, frequency=f_eff,
                                   bvp_tol=opt["bvp_tol"])
    defo = _rigid_deformation(n, n_s)
    warm = None if initial is None else initial.info.get("deformation")
    if warm is not None and warm["w"].shape == (n, n_s):
        defo = warm
        if opt["drive"] != "prescribed":
            phi = initial.phi_rad.copy()
    relax = float(opt["relaxation"])
    # the BVP solver's preconditioner correction uses its own (unrelaxed) last iterate
    relax_s = 1.0 if opt["structure"] == "bvp" else float(opt["relaxation_structure"])
    # Anderson acceleration of the whole fixed point (stroke + structural dofs) where the map
    # is a pure function of that state (servo drive; rigid or finite-element structure)
    accel = (opt["acceleration"] == "anderson" and opt["drive"] in ("servo", "prescribed")
             and opt["structure"] in ("rigid", "fd"))
    anderson = _Anderson(int(opt["anderson_depth"])) if accel else None
    converged = False
    diverged = False
    last = None
    means_prev = np.full(4, np.inf)
    change_prev = np.inf
    it = 0
    for it in range(1, int(opt["max_iter"]) + 1):
        omega = 2.0 * np.pi * f_eff
        phi_dot = kinematics.periodic_derivative(phi, dt)
        phi_ddot = kinematics.periodic_second_derivative(phi, dt)
        forces = _aero_cycle(phi, phi_dot, phi_ddot, defo, geo, wing, U, inp.body_angle_rad,
                             omega, dt, aer)
        change = 0.0
        x_in = defo.get("x")
        if solver is not None and it == 1 and opt["pitch_break_preconditioner"]:
            solver.set_torsion_stiffening(_torsion_stiffening(forces, geo, wing, U, aer))
        if solver is not None:
            new = solver.periodic_response(forces["N"], forces["M"], phi_ddot, defo, omega)
            if not _sane(new, wing):
                diverged = True
                if last is not None:
                    break
                new = _rigid_deformation(n, n_s)   # report the rigid first iterate
            scale = max(np.max(np.abs(new["w"])), 1e-6)
            change = float(np.max(np.abs(new["w"] - defo["w"])) / scale)
            defo = new if it == 1 or relax_s == 1.0 or accel else {
                k: defo[k] + relax_s * (new[k] - defo[k]) for k in new}
        torque = _torque(phi_ddot, defo, forces, geo)
        phi_new, f_new, tau_m, avail = _stroke(opt["drive"], inp, torque, phi, phi_dot, phi_ddot,
                                               geo, servo, t, dt, f_eff, n,
                                               float(opt["stroke_limit_rad"]))
        means = np.array([np.mean(forces["lift_t"]), np.mean(forces["thrust_t"]),
                          np.mean(np.abs(torque)), 0.5 * np.ptp(phi_new)])
        scale = np.array([max(abs(means[0]), 1e-2), max(abs(means[0]), 1e-2),
                          max(means[2], 1e-4), max(abs(inp.amplitude_rad), 1e-3)])
        change_means = float(np.max(np.abs(means - means_prev) / scale))
        # stroke shape: a looser criterion (10 x tol) on the pointwise change
        change = max(change, change_means, abs(f_new - f_eff) / f_eff,
                     0.1 * float(np.max(np.abs(phi_new - phi))) / scale[3])
        means_prev = means
        last = _IterationState(phi=phi, phi_dot=phi_dot, phi_ddot=phi_ddot, forces=forces,
                               deformation=defo, torque=torque, servo_torque=tau_m,
                               available_torque=avail)
        if diverged:
            break
        if change < opt["tolerance"]:
            converged = True
            break
        if accel:
            x_new = defo.get("x")
            z = np.concatenate([phi, (np.zeros_like(x_new) if x_in is None else x_in).ravel()]
                               if x_new is not None else [phi])
            g = np.concatenate([phi_new, x_new.ravel()] if x_new is not None else [phi_new])
            z_next = anderson.step(z, g)
            phi = np.clip(z_next[:n], -opt["stroke_limit_rad"], opt["stroke_limit_rad"])
            if x_new is not None:
                defo = solver.fields_from_dofs(z_next[n:].reshape(x_new.shape), omega)
            continue
        if change > 1.2 * change_prev and it > 2:
            relax = max(0.5 * relax, 0.1)           # oscillating fixed point: damp it
        change_prev = change
        phi = phi + relax * (phi_new - phi)
        if f_new != f_eff:
            f_eff = f_eff + relax * (f_new - f_eff)
            dt = 1.0 / (f_eff * n)
            t = np.arange(n) * dt
    state = replace(last, t=t, f_eff=f_eff, converged=converged, iterations=it)
    res = _result(inp, wing, servo, geartrain, opt, U, state)
    res.info["diverged"] = diverged
    return res


def saturation_voltage(result: CycleResult, servo: dict) -> float:
    """Lowest supply voltage at which a converged, unsaturated cycle stays unsaturated. [V]

    An unsaturated servo follows the command exactly, so the whole fixed point (stroke,
    deformation, loads, required torque) does not depend on the supply voltage; only the
    geartrain term ``P_acc/V`` of the current does. The cycle at any voltage ``V`` is therefore
    the same cycle as long as, at every step ``k``, the servo's torque demand ``d_k`` stays inside
    the bandwidth of :func:`fwav_ident.models.kinematics.servo_track` at ``V``
    (``|d_k| < tau_s(V) (1 - |v_k|/omega_0(V))`` while driving, ``|d_k| < tau_s(V)`` while
    braking, ``v_k`` the achieved rate) and the required torque stays below stall
    (``|tau_k| < tau_s(V)``). Both limits rise with ``V`` (``a1, b1 > 0``), so the set of such
    voltages is ``[V_sat, inf)``; this returns ``V_sat`` (bisection to 1e-9 V).

    Parameters
    ----------
    result : CycleResult
        A cycle solved with the servo drive at some voltage ``V_ref``.
    servo : dict
        Bandwidth coefficients ``a0, a1, b0, b1`` (docs/model-forms.md section 1).

    Returns
    -------
    float
        ``V_sat`` [V]; ``nan`` when the cycle is unconverged, saturated or stalled at its own
        voltage, or was solved with another drive than the velocity-saturated servo.
    """
    if (result.info.get("drive") != "servo" or not result.converged
            or result.saturated_fraction > 0 or result.servo_torque_Nm is None):
        return float("nan")
    a0, a1, b0, b1 = (float(servo[k]) for k in ("a0", "a1", "b0", "b1"))
    if not (a1 > 0 and b1 > 0):
        return float("nan")
    demand = np.abs(np.asarray(result.servo_torque_Nm, dtype=float))
    phi = np.asarray(result.phi_rad, dtype=float)
    dt = float(result.t_s[1] - result.t_s[0])
    rate = (phi - np.roll(phi, 1)) / dt
    driving = np.asarray(result.servo_torque_Nm) * rate >= 0.0
    speed = np.abs(rate)
    required = float(np.max(np.abs(result.torque_Nm)))

    def margin(v):
        ts = float(stall_torque(v, a0, a1))
        avail = np.where(driving, available_torque(speed, v, a0, a1, b0, b1), max(ts, 0.0))
        return min(float(np.min(avail - demand)), ts - required)

    hi = float(result.info.get("voltage_V", np.nan))
    if not (np.isfinite(hi) and margin(hi) > 0):
        return float("nan")
    lo = 0.0
    while hi - lo > 1e-9:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if margin(mid) > 0 else (mid, hi)
    return hi


class _Anderson:
    """Anderson (type II) acceleration of a fixed point ``z = g(z)`` (Walker & Ni 2011)."""

    def __init__(self, depth):
        self.depth = max(int(depth), 0)
        self.g_hist: list[np.ndarray] = []
        self.f_hist: list[np.ndarray] = []

    def step(self, z, g):
        f = g - z
        self.g_hist.append(g)
        self.f_hist.append(f)
        if len(self.f_hist) > self.depth + 1:
            self.g_hist.pop(0)
            self.f_hist.pop(0)
        if len(self.f_hist) < 2 or self.depth == 0:
            return g
        dF = np.stack([b - a for a, b in zip(self.f_hist, self.f_hist[1:], strict=False)], 1)
        dG = np.stack([b - a for a, b in zip(self.g_hist, self.g_hist[1:], strict=False)], 1)
        gamma = np.linalg.lstsq(dF, f, rcond=1e-10)[0]
        z_next = g - dG @ gamma
        if not np.all(np.isfinite(z_next)):
            self.g_hist, self.f_hist = [g], [f]
            return g
        return z_next


@dataclass(frozen=True)
class _IterationState:
    """The last iterate of :func:`solve_cycle`'s fixed point, as :func:`_result` reads it.

    Arrays are over one period of ``n_steps`` samples. ``t`` and ``f_eff`` are the time grid and
    achieved frequency at the end of the loop (they move with a crank-rocker drive).
    """

    phi: np.ndarray                  # stroke angle [rad]
    phi_dot: np.ndarray              # [rad/s]
    phi_ddot: np.ndarray             # [rad/s^2]
    forces: dict                     # _aero_cycle's strip loads and force histories
    deformation: dict                # structural fields (w, th, nodes, ...)
    torque: np.ndarray               # required servo output torque per wing [N m]
    servo_torque: np.ndarray         # torque the servo delivers [N m]
    available_torque: np.ndarray     # torque available at the servo's speed [N m]
    t: np.ndarray | None = None      # time grid [s]
    f_eff: float = 0.0               # achieved flapping frequency [Hz]
    converged: bool = False
    iterations: int = 0


def _result(inp, wing, servo, geartrain, opt, U, state: _IterationState) -> CycleResult:
    """The :class:`CycleResult` of a final iterate (forces, currents, feasibility)."""
    t, f_eff, phi, phi_dot, phi_ddot = state.t, state.f_eff, state.phi, state.phi_dot, \
        state.phi_ddot
    forces, defo, torque = state.forces, state.deformation, state.torque
    tau_m, avail = state.servo_torque, state.available_torque
    converged, iterations = state.converged, state.iterations
    aer, tail, body = opt["aero"], opt["tail"], opt["body"]
    if opt["mode"] == "bench":
        lift_tail, drag = 0.0, 0.0
    else:
        lift_tail, drag_tail = aero.tail_forces(
            airspeed=U, incidence=inp.body_angle_rad + inp.tail_angle_rad,
            area=float(tail["area_m2"]), rho=aer["rho_kg_m3"], cd_crossflow=aer["cd_crossflow"],
            cf=float(tail["cf"]), model=str(tail["model"]))
        drag = float(drag_tail) + 0.5 * aer["rho_kg_m3"] * U**2 * float(body["drag_area_m2"])
    v = float(inp.voltage_V)
    if opt["drive"] == "prescribed":            # bench: no servo or geartrain model involved
        servo = {"a0": np.inf, "a1": 0.0, "i0": 0.0, "k_tau": np.inf}
        geartrain = {"p0": 0.0, "p1": 0.0, "p2": 0.0}
    p_acc = acceleration_power(phi_ddot, float(geartrain["p0"]), float(geartrain["p1"]),
                               float(geartrain["p2"]))
    i_servo = supply_current(torque, float(servo["i0"]), float(servo["k_tau"])) + p_acc / v
    current = opt["n_servos"] * i_servo
    amp = 0.5 * float(np.max(phi) - np.min(phi))
    mean_angle = 0.5 * float(np.max(phi) + np.min(phi))
    st = kinematics.strouhal_number(f_eff, wing.semispan_m, amp, mean_angle, U)
    tau_s = float(stall_torque(v, servo["a0"], servo["a1"]))
    stalled = bool(np.any(np.abs(torque) >= tau_s))
    on_stop = bool(np.max(np.abs(phi)) >= float(opt["stroke_limit_rad"]) * (1 - 1e-9))
    feasible = bool(converged and not stalled and not on_stop
                    and amp >= opt["min_amplitude_ratio"] * abs(inp.amplitude_rad))
    lift_w = float(np.mean(forces["lift_t"]))
    thrust = float(np.mean(forces["thrust_t"]))
    w_nodes = defo.get("w_nodes")
    return CycleResult(
        lift_N=lift_w + float(lift_tail), thrust_N=thrust, drag_N=drag,
        achieved_amplitude_rad=amp, strouhal=st, feasible=feasible, converged=converged,
        t_s=t, current_A=current, mean_current_A=float(np.mean(current)),
        mean_power_W=v * float(np.mean(current)), torque_Nm=torque, phi_rad=phi,
        phi_dot_rad_s=phi_dot, tip_deflection_m=None if w_nodes is None else w_nodes[:, -1],
        bending_m=w_nodes, net_thrust_N=thrust - drag, lift_wings_N=lift_w,
        lift_tail_N=float(lift_tail), achieved_frequency_Hz=f_eff,
        achieved_mean_angle_rad=mean_angle, torque_available_Nm=avail, servo_torque_Nm=tau_m,
        lift_t_N=forces["lift_t"], thrust_t_N=forces["thrust_t"],
        twist_tip_rad=defo.get("th_tip"), bending_y_m=defo.get("y_nodes"),
        separation_min_fraction=float(np.min(forces["x"])),
        saturated_fraction=float(np.mean(np.abs(tau_m) >= avail * (1 - 1e-9))),
        mean_shaft_power_W=float(opt["n_servos"] * np.mean(torque * phi_dot)),
        acceleration_power_W=np.asarray(p_acc, dtype=float), iterations=iterations,
        info={"stalled": stalled, "on_stop": on_stop, "stall_torque_Nm": tau_s, "structure": opt["structure"],
              "drive": opt["drive"], "mode": opt["mode"],
              "n_servos": int(opt["n_servos"]), "voltage_V": v, "deformation": defo,
              "phi_ddot_rad_s2": phi_ddot})
