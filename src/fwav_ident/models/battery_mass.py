"""Battery pack mass versus rated capacity (docs/equations.md section 3.5).

[Roberts2019] does not print the mass of its 400–1800 mAh packs (its Appendix 2 was lost). The
trade space only needs a smooth, documented capacity–mass law, so a linear law for two-cell
lithium-polymer packs is used::

    m_b = m_0 + k_m * Q_mAh                                                [kg]

``m_0`` is the capacity-independent part (leads, connector, wrap) and ``k_m`` the specific mass of
the cells per unit capacity.

References
----------
.. [1] docs/equations.md section 3.5: linear 2S LiPo law with k_m ≈ 0.05–0.06 g/mAh for typical
   commercial packs (tagged MEMORY there: a recollection of catalogue masses, not a cited table).
.. [2] [Roberts2019]: the battery sizing trade-off
   ("excessive mass will prevent flight", [Roberts2019, sec. Results]) that this law feeds.
"""

from __future__ import annotations

import numpy as np

#: Default specific mass of 2S LiPo cells: 0.055 g/mAh, the middle of docs/equations.md section 3.5's range. [kg/mAh]
K_M_DEFAULT = 0.055e-3
#: Default capacity-independent mass (leads, connector, wrap). [kg]
M_0_DEFAULT = 2.0e-3


def battery_mass(capacity_mAh, m_0=M_0_DEFAULT, k_m=K_M_DEFAULT):
    """Mass of a two-cell LiPo pack of a given rated capacity, ``m_0 + k_m*Q_mAh``.

    Parameters
    ----------
    capacity_mAh : array_like
        Rated capacity of the pack. [mA h]
    m_0 : float, optional
        Capacity-independent mass (leads, connector, wrap). [kg]
    k_m : float, optional
        Specific mass per unit rated capacity. [kg/(mA h)]

    Returns
    -------
    numpy.ndarray
        Pack mass. [kg]

    Raises
    ------
    ValueError
        If a capacity is not positive and finite.

    Notes
    -----
    Linear in capacity for a fixed cell count and chemistry; valid for the 2S packs of the trade
    space (about 300–2000 mAh), where catalogue masses fall within a few grams of the line. With
    the defaults an 850 mAh pack weighs 48.8 g and a 1300 mAh pack 73.5 g.

    References
    ----------
    docs/equations.md section 3.5 (law and k_m range, MEMORY).
    """
    q = np.asarray(capacity_mAh, dtype=float)
    if np.any(~np.isfinite(q)) or np.any(q <= 0):
        raise ValueError(f"battery_mass: capacity must be positive and finite [mA h], got {capacity_mAh!r}")
    return m_0 + k_m * q


def battery_weight(capacity_mAh, gravity=9.80665, m_0=M_0_DEFAULT, k_m=K_M_DEFAULT):
    """Weight of the pack, ``g*(m_0 + k_m*Q_mAh)``.

    Parameters
    ----------
    capacity_mAh : array_like
        Rated capacity of the pack. [mA h]
    gravity : float, optional
        Gravitational acceleration. [m/s^2]
    m_0 : float, optional
        Capacity-independent mass. [kg]
    k_m : float, optional
        Specific mass per unit rated capacity. [kg/(mA h)]

    Returns
    -------
    numpy.ndarray
        Pack weight. [N]
    """
    return gravity * battery_mass(capacity_mAh, m_0=m_0, k_m=k_m)
