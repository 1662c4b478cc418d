"""The coupled vehicle model at a flight segment's measured conditions.

What the flight validation predicts for one steady segment: the conditions a coupled-model run
takes from the segment (:func:`segment_conditions`) and one converged flapping cycle of
:func:`fwav_ident.models.cycle.solve_cycle` at them (:func:`run_vehicle_model`). Pure: parameter
files and configuration in as dicts, a dict out; :mod:`fwav_ident.pipeline.flight` does the I/O
and the comparison bookkeeping.

References
----------
[Roberts2019, Fig. 19] (measured vs simulated plunge), [Roberts2019, Table 3] (lift per segment);
docs/model-forms.md section 5.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

__all__ = ["CONDITIONS", "segment_conditions", "run_vehicle_model"]

#: Conditions a coupled-model run needs from a segment.
CONDITIONS = ("voltage_V", "flap_frequency_Hz", "airspeed_m_s", "pitch_rad", "plunge_amplitude_rad")


def segment_conditions(seg: dict) -> tuple[dict | None, list[str]]:
    """The conditions a coupled-model run takes from a segment, and the names of those missing.

    Parameters
    ----------
    seg : dict
        One steady segment of ``results/flight/<run_id>.json`` (values in SI units).

    Returns
    -------
    conditions : dict or None
        ``{name: float}`` for every name of :data:`CONDITIONS`; None when any is missing.
    missing : list of str
        The names of :data:`CONDITIONS` the segment lacks (``None`` values count as missing).
    """
    missing = [k for k in CONDITIONS if seg.get(k) is None]
    return (None if missing else {k: float(seg[k]) for k in CONDITIONS}), missing


def run_vehicle_model(conditions: dict, *, wing: str, servo: dict, geartrain: dict,
                      vehicle_cfg: dict, options: dict,
                      wing_params: dict[str, float] | None = None) -> dict:
    """One converged flapping cycle of the coupled model at a segment's measured conditions.

    Parameters
    ----------
    conditions : dict
        ``voltage_V`` [V], ``flap_frequency_Hz`` [Hz], ``airspeed_m_s`` [m/s], ``pitch_rad``
        [rad], ``plunge_amplitude_rad`` [rad] and optionally ``plunge_mean_rad`` [rad],
        ``climb_m_s`` [m/s] (from the segment).
    wing : str
        Wing name (sidecar ``vehicle.wing``), built from ``vehicle.wings.<wing>``.
    servo, geartrain : dict
        Parameter files (contract shape) of the fitted servo and geartrain.
    vehicle_cfg : dict
        ``config/vehicle.yaml`` (wing geometry, aero constants, cycle solver options).
    options : dict
        ``flight.validation``: ``commanded_amplitude_rad`` [rad] (default: the measured
        amplitude) and ``cycle`` (solver option overrides).
    wing_params : dict, optional
        ``GJ_Nm2`` [N m^2], ``EI_Nm2`` [N m^2], ``gk_k2`` [-] replacing the config values of the
        wing (identified or flight-calibrated, :mod:`fwav_ident.validation.flight_calibration`).

    Returns
    -------
    dict
        ``lift_N`` [N] (cycle mean, wings and tail), ``power_W`` [W], ``current_A`` [A] (mean
        pack current), ``achieved_amplitude_rad`` [rad], ``strouhal`` [-], ``feasible``,
        ``converged``, ``phase`` [-] and ``plunge_rad`` [rad] (one cycle).

    Notes
    -----
    The body angle the model needs is relative to the flight velocity: the measured pitch minus
    the flight-path angle, ``theta_a = pitch - atan2(climb, U)``. The servo is commanded at the
    measured frequency and (unless configured) the measured amplitude, so a model whose servo
    cannot deliver that amplitude at the measured voltage shows it as a smaller simulated
    amplitude ([Roberts2019, Fig. 19]: "flapping bandwidth").
    """
    from fwav_ident.fitting.paramfile import values
    from fwav_ident.models.cycle import CycleInput, cycle_options_from_config, solve_cycle
    from fwav_ident.vehicle_config import wing_from_config

    climb = conditions.get("climb_m_s") or 0.0
    path_angle = float(np.arctan2(climb, conditions["airspeed_m_s"]))
    commanded = options.get("commanded_amplitude_rad") or conditions["plunge_amplitude_rad"]
    inp = CycleInput(
        airspeed_m_s=conditions["airspeed_m_s"],
        body_angle_rad=conditions["pitch_rad"] - path_angle,
        flap_frequency_Hz=conditions["flap_frequency_Hz"], amplitude_rad=float(commanded),
        voltage_V=conditions["voltage_V"], mean_angle_rad=conditions.get("plunge_mean_rad") or 0.0,
    )
    w = wing_from_config(str(wing), vehicle_cfg)
    wp = dict(wing_params or {})
    w = replace(w, GJ_Nm2=float(wp.get("GJ_Nm2", w.GJ_Nm2)),
                EI_root_Nm2=float(wp.get("EI_Nm2", w.EI_root_Nm2)))
    cyc = cycle_options_from_config(vehicle_cfg, **dict(options.get("cycle") or {}))
    if "gk_k2" in wp:
        cyc["aero"] = {**cyc["aero"], "gk_k2": float(wp["gk_k2"])}
    res = solve_cycle(inp, w, values(servo), values(geartrain), cyc)
    n = len(res.phi_rad)
    return {"lift_N": res.lift_N, "power_W": res.mean_power_W, "current_A": res.mean_current_A,
            "achieved_amplitude_rad": res.achieved_amplitude_rad,
            "strouhal": res.strouhal, "feasible": res.feasible, "converged": res.converged,
            "phase": (np.arange(n) / n).tolist(), "plunge_rad": np.asarray(res.phi_rad).tolist()}
