"""Canonical signal names, units and log kinds (docs/data-contract.md sections 1, 2, 4 and 6).

One quantity, one name, one unit: the unit is part of every canonical column name, and every
column inside the package is SI (temperature in degrees Celsius is the one exception).
"""

from __future__ import annotations

#: Log kinds and the folder under ``raw_data/`` that holds each.
KINDS: tuple[str, ...] = ("dynamometer", "geartrain_sweep", "driveline_sweep", "discharge", "flight",
                          "wing_bench")
CSV_KINDS: tuple[str, ...] = ("dynamometer", "geartrain_sweep", "driveline_sweep", "discharge", "wing_bench")

#: File extensions that are logs, per kind (case-sensitive, as the contract lists them).
LOG_EXTENSIONS: dict[str, tuple[str, ...]] = {
    "dynamometer": (".csv",),
    "geartrain_sweep": (".csv",),
    "driveline_sweep": (".csv",),
    "discharge": (".csv",),
    "flight": (".tlog", ".bin", ".BIN", ".mcap"),
    "wing_bench": (".csv",),
}

#: Sidecar key -> canonical CSV column.
CANONICAL_COLUMNS: dict[str, str] = {
    "time": "time_s",
    "voltage": "voltage_V",
    "current": "current_A",
    "torque": "torque_Nm",
    "speed": "speed_rad_s",
    "angle": "angle_rad",
    "encoder_count": "encoder_count",
    "temperature": "temperature_C",
    "drive_frequency": "drive_frequency_Hz",
    "saturated": "saturated",
    "lift": "lift_N",
    "thrust": "thrust_N",
    "airspeed": "airspeed_m_s",
}

#: Canonical column -> unit string understood by the units library (pint).
#: ``None`` marks a dimensionless count or flag.
CANONICAL_UNITS: dict[str, str | None] = {
    "time_s": "s",
    "voltage_V": "V",
    "current_A": "A",
    "torque_Nm": "N*m",
    "speed_rad_s": "rad/s",
    "angle_rad": "rad",
    "encoder_count": None,
    "temperature_C": "degC",
    "drive_frequency_Hz": "Hz",
    "saturated": None,
    "lift_N": "N",
    "thrust_N": "N",
    "airspeed_m_s": "m/s",
}

#: Required and optional signal keys per CSV kind. A tuple inside ``REQUIRED`` means "one of".
REQUIRED_SIGNALS: dict[str, tuple[str | tuple[str, ...], ...]] = {
    "dynamometer": ("time", "voltage", "current", "torque", "speed"),
    "geartrain_sweep": ("time", "voltage", "current", ("angle", "encoder_count")),
    "driveline_sweep": ("time", "current", "angle"),
    "discharge": ("time", "voltage", "current"),
    "wing_bench": ("time", "lift", "thrust", ("angle", "encoder_count")),
}
OPTIONAL_SIGNALS: dict[str, tuple[str, ...]] = {
    "dynamometer": ("saturated", "temperature"),
    "geartrain_sweep": ("drive_frequency",),
    "driveline_sweep": ("voltage", "drive_frequency"),
    "discharge": ("temperature",),
    "wing_bench": ("voltage", "current", "airspeed", "drive_frequency"),
}

#: Canonical flight signals (docs/data-contract.md section 4), in report order.
FLIGHT_SIGNALS: tuple[str, ...] = (
    "voltage_V",
    "current_A",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "heading_rad",
    "altitude_m",
    "airspeed_m_s",
    "climb_m_s",
    "plunge_left_rad",
    "plunge_right_rad",
)

#: Sidecar ``signals:`` key -> canonical flight signal.
FLIGHT_SIGNAL_KEYS: dict[str, str] = {
    "voltage": "voltage_V",
    "current": "current_A",
    "roll": "roll_rad",
    "pitch": "pitch_rad",
    "yaw": "yaw_rad",
    "heading": "heading_rad",
    "altitude": "altitude_m",
    "airspeed": "airspeed_m_s",
    "climb": "climb_m_s",
    "plunge_left": "plunge_left_rad",
    "plunge_right": "plunge_right_rad",
}

#: Long-format flight table columns.
FLIGHT_TABLE_COLUMNS: tuple[str, ...] = ("time_s", "signal", "value")

#: Model name -> (log kind, sidecar key that names the group, default form).
MODELS: dict[str, tuple[str, str, str]] = {
    "servo": ("dynamometer", "servo.model", "linear-bandwidth"),
    "geartrain": ("geartrain_sweep", "servo.model", "quadratic-acceleration"),
    "battery": ("discharge", "battery.type", "rate-kernel"),
    "driveline": ("driveline_sweep", "load.name", "quadratic-damping"),
}

#: Models whose logs are grouped like those of :data:`MODELS` but whose fit has a rule of its own
#: (not the generic per-model fit rules): model -> (log kind, group key, default form).
#: The wing is fitted per ``wing.name`` from ``wing_bench`` logs (docs/model-forms.md section 6);
#: ``flight_wing`` groups the flight logs by the wing they flew (``vehicle.wing``), whose
#: flight calibration writes the parameter file of a wing without bench logs
#: (:mod:`fwav_ident.pipeline.flight_wing`).
OWN_RULE_MODELS: dict[str, tuple[str, str, str]] = {
    "wing": ("wing_bench", "wing.name", "torsion-gk"),
    "flight_wing": ("flight", "vehicle.wing", "torsion-gk"),
}


def group_key_of(model: str) -> tuple[str, str]:
    """``(log kind, sidecar key naming the group)`` of a model of MODELS or OWN_RULE_MODELS."""
    kind, key, _form = MODELS.get(model) or OWN_RULE_MODELS[model]
    return kind, key


def columns_for_kind(kind: str) -> list[str]:
    """Canonical columns a table of ``kind`` may hold, ``time_s`` first (required then optional)."""
    keys: list[str] = []
    for entry in REQUIRED_SIGNALS[kind] + OPTIONAL_SIGNALS[kind]:
        for key in (entry if isinstance(entry, tuple) else (entry,)):
            if key not in keys:
                keys.append(key)
    return [CANONICAL_COLUMNS[k] for k in keys]
