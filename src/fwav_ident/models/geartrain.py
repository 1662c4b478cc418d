"""Geartrain acceleration losses of the servo (form ``quadratic-acceleration``).

An unloaded servo following a 1–4 Hz sinusoid draws electrical power above its idle power that
grows with the output-shaft angular acceleration (docs/model-forms.md section 2, docs/equations.md
section 2.1):

    P_acc(phi_ddot) = p0 + p1*|phi_ddot| + p2*phi_ddot**2                 [W]

References
----------
.. [1] L. Roberts, H. A. Bruck, S. K. Gupta et al., doi:10.1177/1756829318822325; seed
   [Roberts2019], eq. (5), Figs. 4-5.
"""

from __future__ import annotations

import numpy as np

#: Form names of this model (the default first).
FORMS: tuple[str, ...] = ("quadratic-acceleration",)

#: Parameter name -> unit (docs/model-forms.md section 2).
PARAMETER_UNITS: dict[str, dict[str, str]] = {
    "quadratic-acceleration": {"p0": "W", "p1": "W s^2/rad", "p2": "W s^4/rad^2", "p_idle": "W"},
}


def acceleration_power(acceleration, p0, p1, p2):
    """Electrical power above idle caused by accelerating the geartrain.

    ``P_acc = p0 + p1*|a| + p2*a**2``.

    Parameters
    ----------
    acceleration : array_like
        Instantaneous output-shaft (wing-root) angular acceleration; its sign is ignored. [rad/s^2]
    p0 : float
        Constant term (power above idle while moving). [W]
    p1 : float
        Linear coefficient. [W s^2/rad]
    p2 : float
        Quadratic coefficient (copper loss, ``R*I^2`` with ``I`` proportional to the
        acceleration). [W s^4/rad^2]

    Returns
    -------
    numpy.ndarray
        Electrical power above the idle power ``p_idle``, per servo. [W]

    Notes
    -----
    Fitted on instantaneous samples of ``|phi_ddot|`` (not its envelope) from an unloaded
    1–4 Hz sweep; valid within the fitted acceleration range. The vehicle model adds it as
    electrical power only; ``p_idle`` is not added there because the servo's ``i0`` already
    carries the idle draw (docs/model-forms.md section 2).

    References
    ----------
    [Roberts2019, eq. 5; sec. Actuator model], Fig. 5; docs/equations.md section 2.1.
    """
    a = np.abs(np.asarray(acceleration, dtype=float))
    return p0 + p1 * a + p2 * a * a
