"""Synthetic flight-recorder logs of a Robo-Raven-like flapping-wing vehicle.

Each flight is a deterministic profile (:class:`FlightProfile`) sampled at about 100 Hz with slight
clock jitter, a few dropped samples and seeded sensor noise, then written in the lab's formats: a
MAVLink 2 telemetry log (``.tlog``) and an MCAP file with JSON channels, each with its sidecar.

The flight: climb-out, a steady cruise, a banked turn (roll about 0.4 rad, yaw rate g tan(phi)/V),
a second steady cruise. Both wings plunge sinusoidally at the flap frequency with slightly
different amplitudes; the 2S pack sags from 8.2 V towards 7.4 V.

The example flights are **trimmed with the vehicle model** (:mod:`fwav_ident.synth.flight_trim`):
wing C's true parameters (the wing-bench truth), the servo and geartrain truths of the lab; the
body angle and airspeed of the cruise and of the turn are those of steady flight (lift carries the
weight, thrust equals drag), and the pack current over each cycle is the model's. The true cruise
windows, flap frequency, plunge amplitude, airspeed, pitch, lift and current go into the
sidecar's ``synthetic.truth.flight``, the parameters flown into ``synthetic.truth.vehicle``. The
pack voltage is a prescribed sag (not the battery model), so the model's current at the measured
voltage is a prediction of the servo and geartrain truths only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from fwav_ident import atomic
from fwav_ident.io.mcap_writer import write_mcap_json
from fwav_ident.io.tlog_writer import write_tlog

G = 9.80665
#: Host clock of the ground station at vehicle boot (2026-05-02T10:00:00Z) [s since epoch].
HOST_EPOCH_AT_BOOT = 1777716000.0
#: Telemetry-link latency from vehicle to ground station [s], plus up to LINK_JITTER_S.
LINK_LATENCY_S = 0.035
LINK_JITTER_S = 0.002


@dataclass(frozen=True)
class FlightProfile:
    """Noise-free time histories of one flight on the vehicle clock (seconds since boot).

    All parameters are SI; ``t_start_s`` is the vehicle clock at the first sample.
    """

    t_start_s: float = 12.0
    duration_s: float = 70.0
    flap_frequency_Hz: float = 4.0
    plunge_amplitude_left_rad: float = 0.41
    plunge_amplitude_right_rad: float = 0.39
    plunge_mean_rad: float = 0.05
    airspeed_m_s: float = 5.0
    climb_s: float = 8.0
    climb_rate_m_s: float = 1.0
    turn: tuple[float, float] = (32.0, 42.0)   # seconds after t_start
    turn_roll_rad: float = 0.4
    pitch_rad: float = 0.35   # the paper's flight-test angle of attack [Roberts2019, sec. Validation], level cruise
    v_start_V: float = 8.2
    v_end_V: float = 7.4
    current_mean_A: float = 3.4
    current_ripple_A: float = 0.5
    resistance_ohm: float = 0.12
    phase_rad: float = 0.3
    #: Trimmed cruise and turn (:class:`fwav_ident.synth.flight_trim.Trim`); when given they set
    #: airspeed, pitch and current instead of the constants above.
    cruise_trim: object | None = None
    turn_trim: object | None = None

    @property
    def t_end_s(self) -> float:
        return self.t_start_s + self.duration_s

    def segments(self) -> list[list[float]]:
        """Steady cruise windows ``[[t0, t1], ...]`` on the vehicle clock [s]."""
        a, b = self.turn
        t0 = self.t_start_s
        return [[t0 + self.climb_s + 2.0, t0 + a - 1.0], [t0 + b + 2.0, self.t_end_s - 2.0]]

    def _roll(self, tau: np.ndarray) -> np.ndarray:
        a, b = self.turn
        ramp = 2.0   # raised-cosine entry and exit [s]
        w = np.clip(np.minimum(tau - a, b - tau) / ramp, 0.0, 1.0)
        return self.turn_roll_rad * 0.5 * (1.0 - np.cos(np.pi * w))

    def _yaw(self, tau: np.ndarray) -> np.ndarray:
        grid = np.linspace(0.0, self.duration_s, int(self.duration_s * 200) + 1)
        rate = G * np.tan(self._roll(grid)) / self._airspeed(grid)
        yaw = 0.6 + np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(grid))))
        return np.interp(tau, grid, yaw)

    def _airspeed(self, tau: np.ndarray) -> np.ndarray:
        w = self._roll(tau) / self.turn_roll_rad
        if self.cruise_trim is not None:
            c, t = self.cruise_trim, self.turn_trim or self.cruise_trim
            return c.airspeed_m_s + (t.airspeed_m_s - c.airspeed_m_s) * w
        return self.airspeed_m_s - 0.2 * w

    def _trim_pitch(self, tau: np.ndarray) -> np.ndarray:
        """Body angle of the trim (cruise to turn by bank) plus the flight-path angle. [rad]"""
        c, t = self.cruise_trim, self.turn_trim or self.cruise_trim
        w = self._roll(tau) / self.turn_roll_rad
        body = c.body_angle_rad + (t.body_angle_rad - c.body_angle_rad) * w
        return body + np.arctan2(self._climb(tau), self._airspeed(tau))

    def _trim_current(self, tau: np.ndarray, flap: np.ndarray) -> np.ndarray:
        """Pack current of the trimmed cycles at the flap phase (cruise to turn by bank). [A]"""
        c, t = self.cruise_trim, self.turn_trim or self.cruise_trim
        w = self._roll(tau) / self.turn_roll_rad
        ph = np.mod(flap / (2 * np.pi), 1.0)

        def wave(tr):
            return np.interp(ph, np.asarray(tr.phase), np.asarray(tr.current_A), period=1.0)

        return wave(c) + (wave(t) - wave(c)) * w

    def _climb(self, tau: np.ndarray) -> np.ndarray:
        """Climb-out at ``climb_rate_m_s`` easing (over about a second) into a gentle porpoise."""
        ease = 0.5 * (1.0 - np.tanh((tau - self.climb_s) / 0.8))
        porpoise = 0.3 * 2 * np.pi / 40.0 * np.cos(2 * np.pi * (tau - self.climb_s) / 40.0)
        return self.climb_rate_m_s * ease + (1.0 - ease) * porpoise

    def _altitude(self, tau: np.ndarray) -> np.ndarray:
        grid = np.linspace(-1.0, self.duration_s + 1.0, int((self.duration_s + 2.0) * 200) + 1)
        rate = self._climb(grid)
        alt = np.concatenate(([0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(grid))))
        return np.interp(tau, grid, alt - np.interp(0.0, grid, alt))

    def _flap(self, t: np.ndarray) -> np.ndarray:
        return 2 * np.pi * self.flap_frequency_Hz * t + self.phase_rad

    def clean(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """Noise-free canonical signals at vehicle times ``t`` [s]."""
        t = np.asarray(t, dtype=np.float64)
        tau = t - self.t_start_s
        flap = self._flap(t)
        if self.cruise_trim is not None:
            current = self._trim_current(tau, flap)
            i_mean = self.cruise_trim.mean_current_A
            pitch = self._trim_pitch(tau)
        else:
            current = (self.current_mean_A + 0.2 * self._roll(tau) / self.turn_roll_rad
                       + self.current_ripple_A * np.sin(flap))
            i_mean = self.current_mean_A
            pitch = np.full_like(tau, self.pitch_rad)
        frac = np.clip(tau / self.duration_s, 0.0, 1.0)
        v_rest = self.v_start_V - (self.v_start_V - self.v_end_V) * (0.25 * (1 - np.exp(-frac / 0.05)) + 0.75 * frac)
        yaw = self._yaw(tau)
        return {
            "voltage_V": v_rest - self.resistance_ohm * (current - i_mean),
            "current_A": current,
            "roll_rad": self._roll(tau),
            "pitch_rad": pitch + 0.01 * np.sin(flap + 1.0),
            "yaw_rad": np.angle(np.exp(1j * yaw)),
            "heading_rad": np.mod(yaw, 2 * np.pi),
            "altitude_m": self._altitude(tau),
            "airspeed_m_s": self._airspeed(tau),
            "climb_m_s": self._climb(tau),
            "plunge_left_rad": self.plunge_mean_rad + self.plunge_amplitude_left_rad * np.sin(flap),
            "plunge_right_rad": self.plunge_mean_rad + self.plunge_amplitude_right_rad * np.sin(flap - 0.02),
        }

    def truth(self) -> dict:
        """Flat truth for the sidecar's ``synthetic.truth.flight`` (cruise values)."""
        out = {
            "flap_frequency_Hz": self.flap_frequency_Hz,
            "plunge_amplitude_rad": 0.5 * (self.plunge_amplitude_left_rad + self.plunge_amplitude_right_rad),
            "plunge_amplitude_left_rad": self.plunge_amplitude_left_rad,
            "plunge_amplitude_right_rad": self.plunge_amplitude_right_rad,
            "airspeed_m_s": self.airspeed_m_s,
            "segments": [[round(a, 3), round(b, 3)] for a, b in self.segments()],
        }
        c = self.cruise_trim
        if c is not None:
            out.update(airspeed_m_s=round(c.airspeed_m_s, 4), pitch_rad=round(c.body_angle_rad, 4),
                       lift_N=round(c.lift_N, 4), current_A=round(c.mean_current_A, 4))
        return out

    def vehicle_truth(self) -> dict | None:
        """Parameters and trims the flight was flown with (``synthetic.truth.vehicle``)."""
        if self.cruise_trim is None:
            return None
        from fwav_ident.synth.flight_trim import truths

        def brief(t):
            return {"body_angle_rad": round(t.body_angle_rad, 5),
                    "airspeed_m_s": round(t.airspeed_m_s, 5), "lift_N": round(t.lift_N, 5),
                    "net_thrust_N": round(t.net_thrust_N, 6),
                    "mean_current_A": round(t.mean_current_A, 5),
                    "achieved_amplitude_rad": round(t.achieved_amplitude_rad, 5),
                    "saturated_fraction": round(t.saturated_fraction, 4)}

        return {**truths(), "cruise": brief(self.cruise_trim),
                "turn": brief(self.turn_trim or self.cruise_trim)}


#: Sensor noise (standard deviation) per canonical signal, SI.
NOISE: dict[str, float] = {
    "voltage_V": 0.01, "current_A": 0.03, "roll_rad": 0.005, "pitch_rad": 0.005, "yaw_rad": 0.005,
    "heading_rad": 0.005, "altitude_m": 0.05, "airspeed_m_s": 0.05, "climb_m_s": 0.03,
    "plunge_left_rad": 0.005, "plunge_right_rad": 0.005,
}


def sample_times(profile: FlightProfile, rng: np.random.Generator, rate_Hz: float = 100.0,
                 jitter_s: float = 0.0008, drop_fraction: float = 0.004) -> np.ndarray:
    """Vehicle sample times [s]: a ``rate_Hz`` grid with jitter and a few dropped samples."""
    n = int(round(profile.duration_s * rate_Hz))
    t = profile.t_start_s + np.arange(n) / rate_Hz + rng.uniform(-jitter_s, jitter_s, n)
    keep = rng.random(n) >= drop_fraction
    keep[[0, -1]] = True
    return t[keep]


#: Attitude estimates come out of a filter (EKF/AHRS): their noise is correlated over this time,
#: not white, so derivatives (heading rate) stay physical. [s]
SMOOTH_NOISE_S: dict[str, float] = {"roll_rad": 0.3, "pitch_rad": 0.3, "yaw_rad": 0.3, "heading_rad": 0.3}


def _noise(name: str, t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Sensor noise of standard deviation ``NOISE[name]``: white, or first-order low-pass (AR(1))."""
    from scipy.signal import lfilter

    white = rng.normal(0.0, NOISE[name], t.size)
    tau = SMOOTH_NOISE_S.get(name)
    if tau is None or t.size < 2:
        return white
    a = float(np.exp(-np.median(np.diff(t)) / tau))
    y_before = rng.normal(0.0, NOISE[name])   # start in the stationary distribution
    return lfilter([np.sqrt(1.0 - a * a)], [1.0, -a], white, zi=[a * y_before])[0]


def noisy(profile: FlightProfile, t: np.ndarray, names: list[str],
          rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Measured signals: the clean profile at ``t`` plus each sensor's noise."""
    clean = profile.clean(t)
    return {k: clean[k] + _noise(k, t, rng) for k in names}


def _tlog_records(profile: FlightProfile, rng: np.random.Generator):
    """MAVLink records (host time, type, fields), sorted by host (reception) time."""
    recs = []

    def add(t_ms: np.ndarray, mtype: str, rows: list[dict]) -> None:
        host = HOST_EPOCH_AT_BOOT + t_ms * 1e-3 + LINK_LATENCY_S + rng.uniform(0, LINK_JITTER_S, t_ms.size)
        recs.extend(zip(host.tolist(), [mtype] * len(rows), rows, strict=True))

    def ms(t: np.ndarray) -> np.ndarray:
        return np.round(t * 1e3)

    t = ms(sample_times(profile, rng)) * 1e-3
    s = noisy(profile, t, ["roll_rad", "pitch_rad", "yaw_rad"], rng)
    add(t * 1e3, "ATTITUDE", [dict(time_boot_ms=int(round(tt * 1e3)), roll=r, pitch=p, yaw=y,
                                   rollspeed=0.0, pitchspeed=0.0, yawspeed=0.0)
                              for tt, r, p, y in zip(t, s["roll_rad"], s["pitch_rad"], s["yaw_rad"], strict=True)])
    for name, sig in (("PLUNGE_L", "plunge_left_rad"), ("PLUNGE_R", "plunge_right_rad")):
        t = ms(sample_times(profile, rng)) * 1e-3
        v = noisy(profile, t, [sig], rng)[sig]
        add(t * 1e3, "NAMED_VALUE_FLOAT", [dict(time_boot_ms=int(round(tt * 1e3)), name=name, value=x)
                                           for tt, x in zip(t, v, strict=True)])
    t = sample_times(profile, rng)
    s = noisy(profile, t, ["heading_rad", "airspeed_m_s", "altitude_m", "climb_m_s"], rng)
    add(t * 1e3, "VFR_HUD", [dict(airspeed=a, groundspeed=a, heading=int(round(np.degrees(h))) % 360,
                                  throttle=60, alt=al, climb=c)
                             for a, h, al, c in zip(s["airspeed_m_s"], s["heading_rad"], s["altitude_m"],
                                                    s["climb_m_s"], strict=True)])
    t = sample_times(profile, rng)
    s = noisy(profile, t, ["voltage_V", "current_A"], rng)
    add(t * 1e3, "BATTERY_STATUS", [_battery_status(v, i) for v, i in zip(s["voltage_V"], s["current_A"], strict=True)])
    t = sample_times(profile, rng, rate_Hz=10.0)
    s = noisy(profile, t, ["voltage_V", "current_A"], rng)
    add(t * 1e3, "SYS_STATUS", [dict(onboard_control_sensors_present=0, onboard_control_sensors_enabled=0,
                                     onboard_control_sensors_health=0, load=300,
                                     voltage_battery=int(round(v * 1e3)), current_battery=int(round(i * 100)),
                                     battery_remaining=80, drop_rate_comm=0, errors_comm=0, errors_count1=0,
                                     errors_count2=0, errors_count3=0, errors_count4=0)
                                for v, i in zip(s["voltage_V"], s["current_A"], strict=True)])
    recs.sort(key=lambda r: r[0])
    return recs


def _battery_status(v: float, i: float) -> dict:
    cell = int(round(v * 1e3 / 2))
    return dict(id=0, battery_function=0, type=1, temperature=2500,
                voltages=[cell, int(round(v * 1e3)) - cell] + [65535] * 8,
                current_battery=int(round(i * 100)), current_consumed=-1, energy_consumed=-1,
                battery_remaining=-1)


def _mcap_channels(profile: FlightProfile, rng: np.random.Generator) -> dict[str, list]:
    groups = {"/battery": {"voltage": "voltage_V", "current": "current_A"},
              "/attitude": {"roll": "roll_rad", "pitch": "pitch_rad", "yaw": "yaw_rad"},
              "/air_data": {"heading": "heading_rad", "airspeed": "airspeed_m_s",
                            "altitude": "altitude_m", "climb": "climb_m_s"},
              "/wing/plunge": {"left": "plunge_left_rad", "right": "plunge_right_rad"}}
    channels: dict[str, list] = {}
    for topic, fields in groups.items():
        t = sample_times(profile, rng, jitter_s=0.0003)
        s = noisy(profile, t, list(fields.values()), rng)
        rows = [{k: round(float(s[sig][j]), 6) for k, sig in fields.items()} for j in range(t.size)]
        channels[topic] = list(zip(t.tolist(), rows, strict=True))
    return channels


#: Mass of the example vehicle (sidecar ``vehicle.mass_kg``). [kg]
EXAMPLE_MASS_KG = 0.375
#: Pack voltage the example trims are solved at (mid-discharge of the prescribed sag). [V]
TRIM_VOLTAGE_V = 7.8


def _trimmed(profile: FlightProfile) -> FlightProfile:
    """``profile`` with its cruise and turn trimmed by the vehicle model (lab truths)."""
    from dataclasses import replace

    from fwav_ident.synth.flight_trim import trim

    amp = round(0.5 * (profile.plunge_amplitude_left_rad + profile.plunge_amplitude_right_rad), 6)
    args = (profile.flap_frequency_Hz, amp, profile.plunge_mean_rad, TRIM_VOLTAGE_V)
    cruise = trim(EXAMPLE_MASS_KG, 0.0, *args)
    turn = trim(EXAMPLE_MASS_KG, profile.turn_roll_rad, *args, cruise.airspeed_m_s,
                cruise.body_angle_rad)
    return replace(profile, cruise_trim=cruise, turn_trim=turn)


def example_profiles(seed: int, trimmed: bool = True) -> dict[str, FlightProfile]:
    """The example flights by file name, varied slightly with ``seed``; ``trimmed``: airspeed,
    pitch and current from the vehicle model (:func:`_trimmed`)."""
    rng = np.random.default_rng(seed)
    d_amp = rng.uniform(-0.01, 0.01)
    profiles = {
        "rr2_example_f1.tlog": FlightProfile(t_start_s=12.0, duration_s=70.0,
                                             plunge_amplitude_left_rad=0.41 + d_amp,
                                             plunge_amplitude_right_rad=0.39 + d_amp),
        "rr2_example_f2.mcap": FlightProfile(t_start_s=25.0, duration_s=75.0, turn=(35.0, 45.0),
                                             airspeed_m_s=5.2,
                                             plunge_amplitude_left_rad=0.40 - d_amp,
                                             plunge_amplitude_right_rad=0.38 - d_amp,
                                             phase_rad=1.1),
    }
    return {k: _trimmed(p) for k, p in profiles.items()} if trimmed else profiles


def write_flight_examples(out_dir: Path, seed: int) -> list[Path]:
    """Write the example flights (logs and sidecars) into ``out_dir``.

    Returns
    -------
    list of Path
        The log files written (each with ``<stem>.yaml`` beside it).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for k, (name, profile) in enumerate(example_profiles(seed).items()):
        rng = np.random.default_rng([seed, k])
        path = out_dir / name
        if path.suffix == ".tlog":
            write_tlog(path, _tlog_records(profile, rng))
        else:
            write_mcap_json(path, _mcap_channels(profile, rng))
        _write_sidecar(path.with_suffix(".yaml"), profile, seed)
        written.append(path)
    return written


def _write_sidecar(path: Path, profile: FlightProfile, seed: int) -> None:
    truth = {"flight": profile.truth()}
    if profile.vehicle_truth() is not None:
        truth["vehicle"] = profile.vehicle_truth()
    meta = {
        "kind": "flight",
        "vehicle": {"mass_kg": EXAMPLE_MASS_KG, "wing": "C", "battery_capacity_mAh": 850},
        "command": {"flap_frequency_Hz": 4.0},
        "synthetic": {"generator": "fwav_ident.synth.flight", "seed": int(seed),
                      "truth": truth},
    }
    atomic.write_text(path, yaml.safe_dump(meta, sort_keys=False))
