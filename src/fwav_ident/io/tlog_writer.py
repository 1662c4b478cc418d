"""Write MAVLink 2 telemetry logs (``.tlog``) for the synthetic lab.

A tlog is what a ground station records: each packet prefixed by the host time at which it was
received, as an 8-byte big-endian count of microseconds since the Unix epoch.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from fwav_ident.atomic import open_binary
from fwav_ident.io.flight_common import import_mavutil

#: A record: (host time [s since epoch], message type such as "ATTITUDE", field values).
Record = tuple[float, str, Mapping[str, Any]]


def write_tlog(path: Path | str, records: Iterable[Record], *, system_id: int = 1,
               component_id: int = 1) -> Path:
    """Write ``records`` as a MAVLink 2 tlog (ardupilotmega dialect).

    Parameters
    ----------
    path : path-like
        Output file (overwritten).
    records : iterable of (host_time_s, msg_type, fields)
        Host time of reception [s since the Unix epoch], the MAVLink message name, and its
        field values by name (``name`` of NAMED_VALUE_FLOAT as str or bytes). Written in the
        order given.
    system_id, component_id : int
        Source of the packets (1, 1 = the autopilot of vehicle 1).

    Returns
    -------
    Path
        ``path``.
    """
    mavlink = import_mavutil().mavlink
    mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
    classes: dict[str, type] = {}
    pack_time = struct.Struct(">Q").pack
    path = Path(path)
    with open_binary(path) as fh:
        for host_s, mtype, fields in records:
            cls = classes.get(mtype)
            if cls is None:
                cls = classes[mtype] = getattr(mavlink, f"MAVLink_{mtype.lower()}_message")
            kwargs = {k: (v.encode() if isinstance(v, str) else v) for k, v in fields.items()}
            buf = cls(**kwargs).pack(mav)
            mav.seq = (mav.seq + 1) % 256
            fh.write(pack_time(int(round(host_s * 1e6))) + buf)
    return path
