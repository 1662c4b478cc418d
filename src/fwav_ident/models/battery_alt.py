"""Alternative battery form ``kibam``: kinetic battery model coupled to the OCV curve.

equations.md section 3.4, Form B (Manwell & McGowan 1993; Jongerden & Haverkort 2009). The charge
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

References
----------
.. [1] J. F. Manwell and J. G. McGowan, "Lead acid battery storage model for hybrid energy
   systems", Solar Energy 50(5):399-405, 1993.
.. [2] M. R. Jongerden and B. R. Haverkort, "Which battery model to use?", IET Software
   3(6):445-457, 2009.
.. [3] ``spec/equations.md`` section 3.4, Form B; GitHub ``Newton1026/BatteryProject``
   ``Octave/kibam.m`` for the structure.
"""

from __future__ import annotations

import numpy as np

from fwav_ident.models.battery import (
    CHEN_OCV,
    first_order_response,
    open_circuit_voltage,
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
