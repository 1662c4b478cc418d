"""Wing planform, mass and stiffness description (wings A–D of the Robo Raven II study).

A :class:`Wing` is one wing (one semispan) with a linearly tapered planform, a front carbon spar
that carries bending and twisting, and a membrane whose mass follows the chord. It is built from
``config/vehicle.yaml`` (``vehicle.wings.<name>``) by
:func:`fwav_ident.vehicle_config.wing_from_config`; the numbers and their sources are
documented there and in ``docs/vehicle-model.md``.

References
----------
[Roberts2019] (Roberts et al., Int. J. Micro Air Vehicles, DOI 10.1177/1756829318822325), Table 1
(not recovered; docs/equations.md section 10) and [Roberts2019, secs. Results, Discussion].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fwav_ident.exceptions import ConfigError


@dataclass(frozen=True)
class Wing:
    """One flexible flapping wing (one semispan).

    Attributes
    ----------
    name : str
        Wing label (``"A"`` … ``"D"``).
    semispan_m : float
        Hinge-to-tip length ``R = b/2``. [m]
    root_chord_m, tip_chord_m : float
        Chord at the hinge and at the tip (linear taper). [m]
    mass_kg : float
        Mass of one wing (spar, stiffeners, membrane). [kg]
    EI_root_Nm2 : float
        Bending stiffness of the front spar at the root ([Roberts2019]'s "section modulus" Z times
        the
        modulus). [N m^2]
    GJ_Nm2 : float
        Torsional stiffness of the wing about the spar (spar plus membrane/stiffeners). [N m^2]
    tension_N : float
        Membrane/spar tension along the span, [Roberts2019, sec. Discussion]. [N]
    EI_taper_exponent : float
        ``EI(y) = EI_root (c(y)/c_root)**p``; 0 for a uniform spar. [-]
    elastic_axis_frac : float
        Elastic (twist) axis position aft of the leading edge, as a fraction of chord. [-]
    cg_offset_frac : float
        Section centre of mass aft of the elastic axis, fraction of chord. [-]
    gyration_frac : float
        Section radius of gyration about the elastic axis, fraction of chord. [-]
    kelvin_voigt_s : float
        Kelvin–Voigt time constant eta (E -> E (1 + eta d/dt)). [s]
    rigging_angle_rad : float
        Mean chord pitch relative to the flapping axis (DeLaurier's theta-bar). [rad]
    hub_inertia_kgm2 : float
        Inertia of the root fitting and servo horn about the flap hinge. [kg m^2]
    """

    name: str
    semispan_m: float
    root_chord_m: float
    tip_chord_m: float
    mass_kg: float
    EI_root_Nm2: float
    GJ_Nm2: float
    tension_N: float = 0.1
    EI_taper_exponent: float = 0.0
    elastic_axis_frac: float = 0.0
    cg_offset_frac: float = 0.3
    gyration_frac: float = 0.45
    kelvin_voigt_s: float = 1.0e-3
    rigging_angle_rad: float = 0.0
    hub_inertia_kgm2: float = 0.0

    def __post_init__(self):
        for name in ("semispan_m", "root_chord_m", "tip_chord_m", "mass_kg", "EI_root_Nm2",
                     "GJ_Nm2"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ConfigError(f"wing {self.name!r}: {name} = {value!r}, expected a positive "
                                  "finite number")

    # -- planform -------------------------------------------------------------------------
    def chord(self, y):
        """Chord at span station ``y`` (0 = hinge, ``semispan_m`` = tip). [m]"""
        eta = np.asarray(y, dtype=float) / self.semispan_m
        return self.root_chord_m + (self.tip_chord_m - self.root_chord_m) * eta

    @property
    def area_m2(self) -> float:
        """Planform area of one wing. [m^2]"""
        return 0.5 * (self.root_chord_m + self.tip_chord_m) * self.semispan_m

    @property
    def aspect_ratio(self) -> float:
        """Aspect ratio of the wing pair, ``b^2 / S`` with ``b = 2R`` and ``S = 2 area``. [-]"""
        return (2.0 * self.semispan_m) ** 2 / (2.0 * self.area_m2)

    @property
    def mean_chord_m(self) -> float:
        """Mean geometric chord. [m]"""
        return self.area_m2 / self.semispan_m

    # -- distributions --------------------------------------------------------------------
    def mass_per_span(self, y):
        """Mass per unit span, proportional to the chord (membrane-dominated). [kg/m]"""
        return self.mass_kg * self.chord(y) / self.area_m2

    def bending_stiffness(self, y):
        """Spar bending stiffness ``EI(y)``. [N m^2]"""
        return self.EI_root_Nm2 * (self.chord(y) / self.root_chord_m) ** self.EI_taper_exponent

    def torsional_stiffness(self, y):
        """Torsional stiffness ``GJ(y)`` (uniform). [N m^2]"""
        return np.full_like(np.asarray(y, dtype=float), self.GJ_Nm2)

    def flap_inertia_kgm2(self) -> float:
        """Rigid-wing inertia about the flap hinge (exact for the linear taper). [kg m^2]"""
        c0, c1, r = self.root_chord_m, self.tip_chord_m, self.semispan_m
        # integral of m(y) y^2 with m proportional to c0 + (c1-c0) y/R
        integral = c0 * r**3 / 3.0 + (c1 - c0) * r**3 / 4.0
        return self.mass_kg / self.area_m2 * integral + self.hub_inertia_kgm2


def empty_weight(wing_mass_kg, baseline_weight_N, baseline_wing_mass_kg, gravity_m_s2=9.80665):
    """Vehicle weight without battery when flying a wing of mass ``wing_mass_kg`` (both wings).

    ``W_0 = W_baseline - 2 g m_baseline_wing + 2 g m_wing``, the baseline being the vehicle of
    [Roberts2019, sec. Results] with its own wing (2.65 N with wing C, all flight systems, no
    battery).

    Parameters
    ----------
    wing_mass_kg : float or array_like
        Mass of one wing flown. [kg]
    baseline_weight_N : float
        Weight without battery of the baseline vehicle. [N]
    baseline_wing_mass_kg : float
        Mass of one wing of the baseline vehicle. [kg]
    gravity_m_s2 : float, optional
        Gravitational acceleration. [m/s^2]

    Returns
    -------
    float or numpy.ndarray
        Weight without battery. [N]
    """
    g = gravity_m_s2
    return baseline_weight_N - 2.0 * g * baseline_wing_mass_kg + 2.0 * g * np.asarray(wing_mass_kg)
