"""A small hand-made wing-bench log for the ingest tests (not collected).

Not physics: a sine plunge at a few dwells framed by rests, and simple forces (a mean lift and a
twice-per-cycle ripple while flapping, a load-cell offset with slow drift, white noise), so the
ingest QC can be checked against known dwells. The physically generated logs come from the
synthetic lab (``fwav-ident synth``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RATE_HZ = 200.0
REST_S = 3.0


@dataclass(frozen=True)
class DwellSpec:
    frequency_Hz: float
    amplitude_rad: float
    duration_s: float


DWELLS = (DwellSpec(4.0, 0.40, 6.0), DwellSpec(3.0, 0.30, 6.0))

META = {
    "kind": "wing_bench",
    "wing": {"name": "C"},
    "servo": {"model": "futaba-s9352hv"},
    "stand": {
        "airspeed_m_s": 5.0,
        "mount_angle_rad": 0.35,
        "load_cell": "ATI Nano17",
        "tare": "rests",
    },
    "excitation": {"dwell_s": 6},
}


def wing_bench_columns(
    rng: np.random.Generator,
    dwells=DWELLS,
    rest_s: float = REST_S,
    rate_hz: float = RATE_HZ,
    angle_noise_rad: float = 1e-3,
    force_noise_N: float = 5e-3,
) -> tuple[dict[str, np.ndarray], list[tuple[float, float]]]:
    """Canonical columns ``time_s, lift_N, thrust_N, angle_rad`` and the flapping spans [s].

    Each dwell is ``angle = A sin(2 pi f (t - t0))`` for whole cycles, with ``rest_s`` of the wing
    stopped at 0 rad before, between and after the dwells.
    """
    total = rest_s * (len(dwells) + 1) + sum(d.duration_s for d in dwells)
    t = np.arange(int(round(total * rate_hz)) + 1) / rate_hz
    angle = np.zeros_like(t)
    ripple = np.zeros_like(t)
    flapping = np.zeros_like(t)
    spans = []
    t0 = rest_s
    for d in dwells:
        m = (t >= t0) & (t < t0 + d.duration_s)
        theta = 2 * np.pi * d.frequency_Hz * (t[m] - t0)
        angle[m] = d.amplitude_rad * np.sin(theta)
        ripple[m] = np.sin(2 * theta)
        flapping[m] = 1.0
        spans.append((t0, t0 + d.duration_s))
        t0 += d.duration_s + rest_s
    zero = 0.05 + 0.002 * t  # load-cell offset and drift [N]
    lift = zero + flapping * 0.30 + 0.20 * ripple + rng.normal(0.0, force_noise_N, t.size)
    thrust = -0.5 * zero + flapping * 0.04 + 0.05 * ripple + rng.normal(0.0, force_noise_N, t.size)
    angle = angle + rng.normal(0.0, angle_noise_rad, t.size)
    return {"time_s": t, "lift_N": lift, "thrust_N": thrust, "angle_rad": angle}, spans
