"""LiPo battery, form ``rate-kernel`` (docs/model-forms.md section 3; [Roberts2019, eqs. 6–8]).

Per cell, with ``n_s`` cells in series, rated capacity ``Q_Ah`` and current ``i`` (positive when
discharging)::

    SOC(t)    = SOC0 - (1/(3600*Q_Ah)) * integral_0^t i dt
    V_oc(SOC) = -ocv_e0*exp(-ocv_e1*SOC) + ocv_c0 + ocv_c1*SOC + ocv_c2*SOC**2 + ocv_c3*SOC**3
    g(i)      = K1 * sign(i) * |i/Q_Ah|**K2
    tau_b * dv_p/dt + v_p = g(i)
    v_cell    = V_oc(SOC) - (r0/Q_Ah)*i - v_p,     v_pack = n_s * v_cell

The discrete solution is exact for a current held constant between samples (zero-order hold):
Coulomb counting is then exact, and the polarisation obeys
``v_p[k+1] = a_k*v_p[k] + (1 - a_k)*g(i[k])`` with ``a_k = exp(-dt_k/tau_b)``.

References
----------
.. [1] M. Chen and G. A. Rincón-Mora, "Accurate electrical battery model capable of predicting
   runtime and I-V performance", IEEE Trans. Energy Convers. 21(2):504-511, 2006.
.. [2] [Roberts2019], eqs. 6-8 and Fig. 7; reconstruction in
   ``docs/equations.md`` section 3.4, Form A, made per cell and binding by ``docs/model-forms.md``.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

#: Chen & Rincón-Mora's OCV coefficients (docs/equations.md section 3.1), the starting values of
#: every fit.
CHEN_OCV: dict[str, float] = {
    "ocv_e0": 1.031,
    "ocv_e1": 35.0,
    "ocv_c0": 3.685,
    "ocv_c1": 0.2156,
    "ocv_c2": -0.1178,
    "ocv_c3": 0.3201,
}

#: Parameter names of the form, in the order of docs/model-forms.md section 3.
PARAMETERS: tuple[str, ...] = ("K1", "K2", "tau_b", "r0", *CHEN_OCV)

#: Units of the parameters (parameter files carry them).
UNITS: dict[str, str] = {
    "K1": "V",
    "K2": "-",
    "tau_b": "s",
    "r0": "ohm A h",
    "ocv_e0": "V",
    "ocv_e1": "-",
    "ocv_c0": "V",
    "ocv_c1": "V",
    "ocv_c2": "V",
    "ocv_c3": "V",
}

#: Relative span of time steps below which a log counts as uniformly sampled.
_UNIFORM_RTOL = 1e-9
#: Largest decay, in time constants, handled in one block of the closed-form recurrence.
_BLOCK_TAUS = 40.0


def open_circuit_voltage(soc, ocv_e0=1.031, ocv_e1=35.0, ocv_c0=3.685, ocv_c1=0.2156,
                         ocv_c2=-0.1178, ocv_c3=0.3201):
    """Open-circuit voltage of one cell against state of charge ([Roberts2019, eq. 6]).

    Parameters
    ----------
    soc : array_like
        State of charge, 1 = full. [-]
    ocv_e0 : float
        Amplitude of the exponential knee at low SOC. [V]
    ocv_e1 : float
        Decay rate of the knee with SOC. [-]
    ocv_c0, ocv_c1, ocv_c2, ocv_c3 : float
        Cubic polynomial coefficients. [V]

    Returns
    -------
    numpy.ndarray
        Open-circuit voltage per cell. [V]

    Notes
    -----
    The defaults are Chen & Rincón-Mora's fit to an 850 mAh polymer Li-ion cell charged to
    4.10 V: ``V_oc(1) = 4.103 V``, ``V_oc(0) = 2.654 V`` (docs/equations.md section 11, check D10).
    For a 4.20 V LiPo the
    six coefficients are refitted; the defaults are only the starting values. Outside
    ``0 <= soc <= 1`` the curve is an extrapolation (used only while a fit explores).

    References
    ----------
    Chen & Rincón-Mora (2006), IEEE Trans. Energy Convers. 21(2):504-511.
    """
    s = np.asarray(soc, dtype=float)
    return -ocv_e0 * np.exp(-ocv_e1 * s) + ocv_c0 + s * (ocv_c1 + s * (ocv_c2 + s * ocv_c3))


def rate_term(current, Q_Ah, K1, K2):
    """Nonlinear discharge-rate term ``g(i) = K1*sign(i)*|i/Q_Ah|**K2`` ([Roberts2019, eq. 8]).

    Parameters
    ----------
    current : array_like
        Cell current, positive when discharging. [A]
    Q_Ah : float
        Rated capacity. [A h]
    K1 : float
        Polarisation gain at 1 C. [V]
    K2 : float
        Rate exponent. [-]

    Returns
    -------
    numpy.ndarray
        Steady polarisation voltage the current drives towards, per cell. [V]

    Notes
    -----
    ``i/Q_Ah`` is the C-rate [1/h]. The term is odd in ``i``, so rests (``i = 0``) and current
    noise around zero are harmless. Because it is nonlinear for ``K2 != 1``, the mean of ``g``
    over a rippled current is not ``g`` of the mean current: average ``g`` over the samples
    (see :func:`cycle_mean_rate_term`).

    References
    ----------
    [Roberts2019, eq. 8] as reconstructed in ``docs/equations.md`` section 3.4 (Form A), made per
    cell and
    capacity-normalised by ``docs/model-forms.md`` section 3.
    """
    c_rate = np.asarray(current, dtype=float) / Q_Ah
    return K1 * np.sign(c_rate) * np.abs(c_rate) ** K2


def cycle_mean_rate_term(current, Q_Ah, K1, K2):
    """Mean of the rate term over samples of one periodic cycle, ``<g(i)>``.

    Parameters
    ----------
    current : array_like
        Current samples, uniformly spaced over one (or several whole) cycles. [A]
    Q_Ah, K1, K2 : float
        As in :func:`rate_term`. [A h], [V], [-]

    Returns
    -------
    float
        Cycle-mean rate term, the ``g_mean`` input of :func:`step`. [V]

    Notes
    -----
    For ``K2 > 1`` Jensen's inequality gives ``<g(i)> >= g(<i>)`` for a current that stays
    positive: ripple costs voltage (docs/model-forms.md section 5). For a ripple of relative
    variance
    ``s2 = var(i)/<i>**2`` the gap is about ``K2*(K2 - 1)/2 * s2``.
    """
    return float(np.mean(rate_term(current, Q_Ah, K1, K2)))


def step(soc, v_p, dt, i_mean, g_mean, Q_Ah, tau_b):
    """Advance SOC and polarisation over one step with cycle-mean inputs.

    Parameters
    ----------
    soc : array_like
        State of charge at the start of the step. [-]
    v_p : array_like
        Polarisation voltage at the start of the step, per cell. [V]
    dt : array_like
        Step length. [s]
    i_mean : array_like
        Mean current over the step (cycle average). [A]
    g_mean : array_like
        Mean rate term over the step, ``<g(i)>`` of the cycle's current. [V]
    Q_Ah : float
        Rated capacity. [A h]
    tau_b : float
        Polarisation time constant. [s]

    Returns
    -------
    soc, v_p : numpy.ndarray
        State of charge [-] and polarisation [V] at the end of the step.

    Notes
    -----
    Exact when the inputs are constant over the step: the polarisation relaxes exponentially
    towards ``g_mean``, the charge falls linearly with ``i_mean``. For a step of whole flapping
    cycles the cycle-mean forcing is exact to first order in ``T_cycle/tau_b`` (the ripple of
    ``v_p`` within a cycle is filtered by the time constant); the test suite checks it against
    :func:`simulate_discharge` of the rippled current.

    References
    ----------
    ``docs/model-forms.md`` sections 3 and 5; ``docs/mission.md`` "Two time scales".
    """
    soc_new = np.asarray(soc, dtype=float) - np.asarray(i_mean, dtype=float) * dt / (3600.0 * Q_Ah)
    a = np.exp(-np.asarray(dt, dtype=float) / tau_b)
    v_new = a * np.asarray(v_p, dtype=float) + (1.0 - a) * np.asarray(g_mean, dtype=float)
    return soc_new, v_new


def terminal_voltage(soc, v_p, current, Q_Ah, n_s, r0, **ocv):
    """Pack terminal voltage ``n_s*(V_oc(SOC) - (r0/Q_Ah)*i - v_p)``.

    Parameters
    ----------
    soc : array_like
        State of charge. [-]
    v_p : array_like
        Polarisation voltage per cell. [V]
    current : array_like
        Pack current, positive when discharging. [A]
    Q_Ah : float
        Rated capacity. [A h]
    n_s : int
        Cells in series. [-]
    r0 : float
        Capacity-specific series resistance; ``R0 = r0/Q_Ah`` per cell. [ohm A h]
    **ocv : float
        ``ocv_e0 ... ocv_c3`` of :func:`open_circuit_voltage` (Chen's values if omitted). [V], [-]

    Returns
    -------
    numpy.ndarray
        Pack terminal voltage. [V]

    Notes
    -----
    The cells are taken as identical (no balancing, no spread in capacity); temperature and
    ageing are not modelled ([Roberts2019] dropped them, [Roberts2019, sec. Validation]).
    """
    cell = (open_circuit_voltage(soc, **ocv) - (r0 / Q_Ah) * np.asarray(current, dtype=float)
            - np.asarray(v_p, dtype=float))
    return n_s * cell


def first_order_response(time_s, forcing, tau, x0=0.0):
    """Exact response of ``tau*dx/dt + x = u`` to ``u`` held constant between samples.

    Parameters
    ----------
    time_s : array_like
        Increasing sample times, uniform or not. [s]
    forcing : array_like
        ``u[k]``, held over ``[t_k, t_{k+1})``. [any unit]
    tau : float
        Time constant, > 0. [s]
    x0 : float
        State at ``time_s[0]``. [unit of forcing]

    Returns
    -------
    numpy.ndarray
        ``x`` at every sample time. [unit of forcing]

    Notes
    -----
    The recurrence is ``x[k+1] = a_k*x[k] + (1 - a_k)*u[k]``, ``a_k = exp(-dt_k/tau)``. Uniform
    sampling uses :func:`scipy.signal.lfilter`; non-uniform sampling uses the closed form
    ``x[n] = P_n*(x0 + sum_{j<n} b_j/P_{j+1})``, ``P_n = exp(-(t_n - t_0)/tau)``, evaluated in
    blocks of at most 40 time constants so that the exponentials stay finite.
    """
    t = np.asarray(time_s, dtype=float)
    u = np.asarray(forcing, dtype=float)
    x = np.empty_like(t)
    x[0] = x0
    if t.size < 2:
        return x
    dt = np.diff(t)
    a = np.exp(-dt / tau)
    b = (1.0 - a) * u[:-1]
    if np.ptp(dt) <= _UNIFORM_RTOL * abs(dt[0]):
        y, _ = lfilter([1.0 - a[0]], [1.0, -a[0]], u[:-1], zi=[a[0] * x0])
        x[1:] = y
        return x
    elapsed = (t - t[0]) / tau
    start, state = 0, float(x0)
    while start < t.size - 1:
        stop = int(np.searchsorted(elapsed, elapsed[start] + _BLOCK_TAUS, side="right"))
        stop = min(max(stop, start + 2), t.size)          # samples start..stop-1
        e = elapsed[start:stop] - elapsed[start]
        grow = np.exp(e[1:])                                # 1/P_{j+1} relative to block start
        x[start + 1:stop] = np.exp(-e[1:]) * (state + np.cumsum(b[start:stop - 1] * grow))
        state = float(x[stop - 1])
        start = stop - 1
    return x


def state_of_charge(time_s, current_A, Q_Ah, soc0=1.0):
    """Coulomb-counted state of charge with the current held between samples ([Roberts2019, eq. 7]).

    Parameters
    ----------
    time_s : array_like
        Increasing sample times. [s]
    current_A : array_like
        Current, positive when discharging. [A]
    Q_Ah : float
        Rated capacity. [A h]
    soc0 : float
        State of charge at ``time_s[0]``. [-]

    Returns
    -------
    numpy.ndarray
        State of charge at every sample. [-]
    """
    t = np.asarray(time_s, dtype=float)
    i = np.asarray(current_A, dtype=float)
    charge = np.concatenate(([0.0], np.cumsum(i[:-1] * np.diff(t))))
    return soc0 - charge / (3600.0 * Q_Ah)


def simulate_discharge(time_s, current_A, Q_Ah, n_s, soc0, K1, K2, tau_b, r0, **ocv):
    """Simulate the terminal voltage of a pack for a logged current (form ``rate-kernel``).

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
        Initial state of charge (the polarisation starts relaxed, ``v_p = 0``). [-]
    K1 : float
        Polarisation gain at 1 C. [V]
    K2 : float
        Rate exponent. [-]
    tau_b : float
        Polarisation time constant. [s]
    r0 : float
        Capacity-specific series resistance. [ohm A h]
    **ocv : float
        ``ocv_e0 ... ocv_c3`` (Chen's values if omitted).

    Returns
    -------
    dict of numpy.ndarray
        ``soc`` [-], ``v_p`` [V per cell], ``v_cell_V`` [V], ``v_pack_V`` [V].

    Notes
    -----
    Exact for a zero-order-hold current: the rate term is evaluated on every raw sample, so a
    current ripple faster than the sampling Nyquist limit is the only thing it cannot see.
    Cost is O(n) and vectorised: a 20 Hz, one-hour log (72 000 samples) takes a few milliseconds
    (benchmarks/bench_fit_battery.py).
    """
    i = np.asarray(current_A, dtype=float)
    soc = state_of_charge(time_s, i, Q_Ah, soc0)
    v_p = first_order_response(time_s, rate_term(i, Q_Ah, K1, K2), tau_b)
    v_cell = open_circuit_voltage(soc, **ocv) - (r0 / Q_Ah) * i - v_p
    return {"soc": soc, "v_p": v_p, "v_cell_V": v_cell, "v_pack_V": n_s * v_cell}


def time_to_cutoff(time_s, voltage_V, cutoff_V):
    """First time the voltage falls to the cutoff, linearly interpolated between samples.

    Parameters
    ----------
    time_s : array_like
        Increasing sample times. [s]
    voltage_V : array_like
        Voltage (cell or pack, in the same basis as ``cutoff_V``). [V]
    cutoff_V : float
        Cutoff voltage, e.g. 3.0 V per cell. [V]

    Returns
    -------
    float
        Time of the first crossing [s]; ``time_s[0]`` if the voltage starts at or below the
        cutoff; ``nan`` if it never reaches it.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(voltage_V, dtype=float)
    below = np.flatnonzero(v <= cutoff_V)
    if below.size == 0:
        return float("nan")
    k = int(below[0])
    if k == 0:
        return float(t[0])
    frac = (v[k - 1] - cutoff_V) / (v[k - 1] - v[k])
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def constant_current_time_to_cutoff(current_A, Q_Ah, soc0, K1, K2, tau_b, r0,
                                    cutoff_V_per_cell=3.0, dt_s=1.0, **ocv):
    """Time for one cell to reach the cutoff at constant current.

    Parameters
    ----------
    current_A : float
        Constant discharge current, > 0. [A]
    Q_Ah : float
        Rated capacity. [A h]
    soc0 : float
        Initial state of charge. [-]
    K1, K2, tau_b, r0 : float
        Rate-kernel parameters. [V], [-], [s], [ohm A h]
    cutoff_V_per_cell : float
        Cutoff voltage. [V]
    dt_s : float
        Time step of the simulation grid. [s]
    **ocv : float
        ``ocv_e0 ... ocv_c3``.

    Returns
    -------
    float
        Time to cutoff [s]; ``nan`` if the cell never reaches it before its charge (times 1.5)
        is spent.
    """
    horizon = 1.5 * 3600.0 * Q_Ah * max(soc0, 1e-3) / current_A
    t = np.arange(0.0, horizon + dt_s, dt_s)
    sim = simulate_discharge(t, np.full_like(t, current_A), Q_Ah, 1, soc0, K1, K2, tau_b, r0,
                             **ocv)
    return time_to_cutoff(t, sim["v_cell_V"], cutoff_V_per_cell)
