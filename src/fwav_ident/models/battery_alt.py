"""Alternative battery forms: ``kibam`` (kinetic battery model) and ``two-rc`` (Chen's network).

``kibam``

docs/equations.md section 3.4, Form B (Manwell & McGowan 1993; Jongerden & Haverkort 2009). The charge
of each cell sits in two wells, an *available* fraction ``c`` and a *bound* fraction ``1 - c``,
joined by a valve of rate constant ``k``. In state-of-charge units (charge divided by
``3600*Q_Ah``), with heights ``h1`` (available) and ``h2`` (bound)::

    SOC      = c*h1 + (1-c)*h2                       Coulomb counting, as in rate-kernel
    delta    = h2 - h1,    (1/k') d(delta)/dt + delta = (1-c)*i / (3600*Q_Ah*k),   k' = k/(c(1-c))
    h1       = SOC - (1-c)*delta                     available state of charge
    v_cell   = V_oc(h1) - (r0/Q_Ah)*i,               v_pack = n_s*v_cell

The height difference is a first-order lag of the current, so a high current draws the available
well down faster than the total charge (capacity derating) and a rest lets it recover. The cell
is empty when ``h1 = 0``; with the OCV knee the voltage collapses before that.

``two-rc``
    Chen & Rincón-Mora's transient network (docs/equations.md section 3.3) with SOC-independent elements,
    scaled by capacity like the rate kernel (``R = r/Q_Ah`` per cell)::

        tau_ts*dv_ts/dt + v_ts = (r_ts/Q_Ah)*i,   tau_tl*dv_tl/dt + v_tl = (r_tl/Q_Ah)*i
        v_cell = V_oc(SOC) - (r0/Q_Ah)*i - v_ts - v_tl

    It is linear in the current: no rate derating beyond the resistive drop, which is what the
    rate kernel's ``K2`` adds.

References
----------
.. [1] J. F. Manwell and J. G. McGowan, "Lead acid battery storage model for hybrid energy
   systems", Solar Energy 50(5):399-405, 1993.
.. [2] M. R. Jongerden and B. R. Haverkort, "Which battery model to use?", IET Software
   3(6):445-457, 2009.
.. [3] ``docs/equations.md`` section 3.4, Form B; GitHub ``Newton1026/BatteryProject``
   ``Octave/kibam.m`` for the structure.
.. [4] M. Chen and G. A. Rincón-Mora, IEEE Trans. Energy Convers. 21(2):504-511, 2006
   (``docs/equations.md`` section 3.3).
"""

from __future__ import annotations

import numpy as np

from fwav_ident.models.battery import (
    CHEN_OCV,
    PARAMETERS,
    UNITS,
    first_order_response,
    open_circuit_voltage,
    simulate_discharge,
    state_of_charge,
)

#: Parameter names of the ``kibam`` form.
PARAMETERS_KIBAM: tuple[str, ...] = ("c", "k", "r0", *CHEN_OCV)

#: Units of the ``kibam`` parameters.
UNITS_KIBAM: dict[str, str] = {
    "c": "-",
    "k": "1/s",
    "r0": "ohm A h",
    "ocv_e0": "V",
    "ocv_e1": "-",
    "ocv_c0": "V",
    "ocv_c1": "V",
    "ocv_c2": "V",
    "ocv_c3": "V",
}


def kibam_time_constant(c, k):
    """Relaxation time of the KiBaM height difference, ``c*(1-c)/k``.

    Parameters
    ----------
    c : float
        Available-charge fraction, ``0 < c < 1``. [-]
    k : float
        Valve rate constant. [1/s]

    Returns
    -------
    float
        Time constant of the recovery effect. [s]
    """
    return c * (1.0 - c) / k


def available_state_of_charge(time_s, current_A, Q_Ah, soc0, c, k):
    """Available-well state of charge ``h1`` for a current held between samples.

    Parameters
    ----------
    time_s : array_like
        Increasing sample times. [s]
    current_A : array_like
        Cell current, positive when discharging. [A]
    Q_Ah : float
        Rated capacity. [A h]
    soc0 : float
        Initial state of charge, both wells level. [-]
    c : float
        Available-charge fraction, ``0 < c < 1``. [-]
    k : float
        Valve rate constant. [1/s]

    Returns
    -------
    soc, h1 : numpy.ndarray
        Total [-] and available [-] state of charge at every sample.

    Notes
    -----
    Exact for a zero-order-hold current; uses the same first-order recurrence as the rate-kernel
    polarisation.
    """
    i = np.asarray(current_A, dtype=float)
    soc = state_of_charge(time_s, i, Q_Ah, soc0)
    forcing = (1.0 - c) * i / (3600.0 * Q_Ah * k)
    delta = first_order_response(time_s, forcing, kibam_time_constant(c, k))
    return soc, soc - (1.0 - c) * delta


def simulate_discharge_kibam(time_s, current_A, Q_Ah, n_s, soc0, c, k, r0, **ocv):
    """Simulate the terminal voltage of a pack for a logged current (form ``kibam``).

    Parameters
    ----------
    time_s : array_like
        Increasing sample times, uniform or not. [s]
    current_A : array_like
        Pack current, positive when discharging, held between samples. [A]
    Q_Ah : float
        Rated capacity. [A h]
    n_s : int
        Cells in series. [-]
    soc0 : float
        Initial state of charge. [-]
    c : float
        Available-charge fraction. [-]
    k : float
        Valve rate constant. [1/s]
    r0 : float
        Capacity-specific series resistance, ``R0 = r0/Q_Ah`` per cell. [ohm A h]
    **ocv : float
        ``ocv_e0 ... ocv_c3`` of :func:`fwav_ident.models.battery.open_circuit_voltage`.

    Returns
    -------
    dict of numpy.ndarray
        ``soc`` [-], ``soc_available`` [-], ``v_cell_V`` [V], ``v_pack_V`` [V].
    """
    i = np.asarray(current_A, dtype=float)
    soc, h1 = available_state_of_charge(time_s, i, Q_Ah, soc0, c, k)
    v_cell = open_circuit_voltage(h1, **ocv) - (r0 / Q_Ah) * i
    return {"soc": soc, "soc_available": h1, "v_cell_V": v_cell, "v_pack_V": n_s * v_cell}


#: Parameter names of the ``two-rc`` form.
PARAMETERS_TWO_RC: tuple[str, ...] = ("r0", "r_ts", "tau_ts", "r_tl", "tau_tl", *CHEN_OCV)

#: Units of the ``two-rc`` parameters.
UNITS_TWO_RC: dict[str, str] = {
    "r0": "ohm A h",
    "r_ts": "ohm A h",
    "tau_ts": "s",
    "r_tl": "ohm A h",
    "tau_tl": "s",
    **{k: v for k, v in UNITS_KIBAM.items() if k.startswith("ocv_")},
}


def simulate_discharge_two_rc(time_s, current_A, Q_Ah, n_s, soc0, r0, r_ts, tau_ts, r_tl,
                              tau_tl, **ocv):
    """Simulate the terminal voltage of a pack for a logged current (form ``two-rc``).

    Parameters
    ----------
    time_s : array_like
        Increasing sample times, uniform or not. [s]
    current_A : array_like
        Pack current, positive when discharging, held between samples. [A]
    Q_Ah : float
        Rated capacity. [A h]
    n_s : int
        Cells in series. [-]
    soc0 : float
        Initial state of charge (both branches start relaxed). [-]
    r0 : float
        Capacity-specific series resistance. [ohm A h]
    r_ts, r_tl : float
        Capacity-specific resistances of the short and long RC branches. [ohm A h]
    tau_ts, tau_tl : float
        Time constants of the short and long branches (Chen: about 33 s and 223 s). [s]
    **ocv : float
        ``ocv_e0 ... ocv_c3``.

    Returns
    -------
    dict of numpy.ndarray
        ``soc`` [-], ``v_ts`` [V], ``v_tl`` [V], ``v_cell_V`` [V], ``v_pack_V`` [V].

    Notes
    -----
    Chen's elements depend on SOC; here they are constants, fitted per battery type. The capacity
    scaling of the resistances is the reconstruction of docs/equations.md section 3.3 (not Chen's).
    """
    i = np.asarray(current_A, dtype=float)
    soc = state_of_charge(time_s, i, Q_Ah, soc0)
    v_ts = first_order_response(time_s, (r_ts / Q_Ah) * i, tau_ts)
    v_tl = first_order_response(time_s, (r_tl / Q_Ah) * i, tau_tl)
    v_cell = open_circuit_voltage(soc, **ocv) - (r0 / Q_Ah) * i - v_ts - v_tl
    return {"soc": soc, "v_ts": v_ts, "v_tl": v_tl, "v_cell_V": v_cell, "v_pack_V": n_s * v_cell}


#: Simulator, parameter names and units of every battery form (default form first).
FORMS: dict[str, tuple] = {
    "rate-kernel": (simulate_discharge, PARAMETERS, UNITS),
    "kibam": (simulate_discharge_kibam, PARAMETERS_KIBAM, UNITS_KIBAM),
    "two-rc": (simulate_discharge_two_rc, PARAMETERS_TWO_RC, UNITS_TWO_RC),
}


def simulate_form(form, time_s, current_A, Q_Ah, n_s, soc0, **params):
    """Simulate any battery form by name with its parameters as keywords.

    Parameters
    ----------
    form : {"rate-kernel", "kibam", "two-rc"}
        Model form (the ``form`` field of a parameter file).
    time_s, current_A : array_like
        Sample times [s] and pack current, positive when discharging [A].
    Q_Ah : float
        Rated capacity. [A h]
    n_s : int
        Cells in series. [-]
    soc0 : float
        Initial state of charge. [-]
    **params : float
        The form's parameters; extra keys are ignored, so a whole ``values(...)`` dict may be passed.

    Returns
    -------
    dict of numpy.ndarray
        At least ``soc``, ``v_cell_V`` and ``v_pack_V``.

    Raises
    ------
    ValueError
        For an unknown form.
    """
    if form not in FORMS:
        raise ValueError(f"unknown battery form {form!r}; expected one of {list(FORMS)}")
    fn, names, _ = FORMS[form]
    return fn(time_s, current_A, Q_Ah, n_s, soc0, **{k: params[k] for k in names})
