"""Flight readers on real third-party logs, checked against independent plain pymavlink loops.

The reference values are computed here with pymavlink's sequential reader (``mavlogfile``, not the
mmap index the reader uses) and DFReader, and for pymavlink-test.BIN also from pymavlink's own
text dump of the log, parsed with a regular expression.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import REALDATA
from fwav_ident.exceptions import LogRejected
from fwav_ident.io.dataflash import read_dataflash
from fwav_ident.io.flight_common import import_dfreader, import_mavutil
from fwav_ident.io.mavlink import read_tlog
from fwav_ident.io.mcap_reader import read_mcap

FLIGHT = REALDATA / "flight"
MCAP = REALDATA / "mcap"


def series(result, signal):
    sub = result.table[result.table["signal"] == signal]
    return sub["time_s"].to_numpy(), sub["value"].to_numpy()


def codes(result_or_exc):
    return {p.code: p.severity for p in result_or_exc.problems}


def plain_battery_status(path):
    """BATTERY_STATUS id 0 by a plain sequential pymavlink loop: (host_s, volts, amps)."""
    log = import_mavutil().mavlogfile(str(path), robust_parsing=True)
    rows = []
    try:
        while (m := log.recv_msg()) is not None:
            if m.get_type() == "BATTERY_STATUS" and m.id == 0:
                cells = [c for c in m.voltages if c != 65535]
                rows.append((m._timestamp, sum(cells) / 1000.0, m.current_battery / 100.0))
    finally:
        log.close()
    return np.array(rows)


def plain_dataflash(path, mtype, fields):
    """Records of ``mtype`` (instance 0 where the message has one) by a plain DFReader loop."""
    reader = import_dfreader().DFReader_binary(str(path))
    rows = []
    try:
        while (m := reader.recv_match(type=mtype)) is not None:
            inst = next((f for f in ("Instance", "Inst", "I") if f in m.fmt.colhash), None)
            if inst is None or getattr(m, inst) == 0:
                rows.append([m.TimeUS * 1e-6] + [getattr(m, f) for f in fields])
    finally:
        reader.close()
    return np.array(rows)


def test_tlog_battery_status_matches_plain_loop():
    path = FLIGHT / "ardusub-small.tlog"
    ref = plain_battery_status(path)
    res = read_tlog(path)
    tv, v = series(res, "voltage_V")
    ti, i = series(res, "current_A")
    assert ref.shape[0] > 100
    assert v.size == ref.shape[0] and i.size == ref.shape[0]
    np.testing.assert_allclose(v, ref[:, 1], atol=1e-3)
    np.testing.assert_allclose(i, ref[:, 2], atol=1e-2)
    # host-clocked messages moved onto the vehicle clock by one constant offset
    np.testing.assert_allclose(tv + res.info["clock"]["host_offset_s"], ref[:, 0], atol=1e-6)
    t_att, _ = series(res, "roll_rad")
    assert t_att.min() - 1.0 < tv.min() and tv.max() < t_att.max() + 1.0
    assert res.info["clock"]["reference"].startswith("time_boot_ms")


def test_tlog_reports_what_it_lacks():
    res = read_tlog(FLIGHT / "ardusub-small.tlog")
    assert res.info["missing"] == ["plunge_left_rad", "plunge_right_rad"]
    assert codes(res)["missing_signals"] == "warning"
    assert "NAMED_VALUE_FLOAT" in res.info["channels"] and "ATTITUDE" in res.info["channels"]
    assert res.info["sample_rate_Hz"]["roll_rad"] == pytest.approx(20.0, rel=0.01)
    assert not any(p.severity == "error" for p in res.problems)


def test_single_battery_status_tlog_gives_one_sample():
    path = FLIGHT / "pymavlink-battery_status.tlog"
    ref = plain_battery_status(path)
    res = read_tlog(path)
    _, v = series(res, "voltage_V")
    _, i = series(res, "current_A")
    assert v.size == 1 and i.size == 1
    assert v[0] == pytest.approx(ref[0, 1], abs=1e-3)
    assert i[0] == pytest.approx(ref[0, 2], abs=1e-2)
    assert codes(res)["no_vehicle_clock"] == "warning"


@pytest.mark.parametrize("name", ["ardusub-small.BIN", "pymavlink-test.BIN"])
def test_dataflash_bat_att_match_plain_dfreader(name):
    path = FLIGHT / name
    res = read_dataflash(path)
    bat = plain_dataflash(path, "BAT", ["Volt", "Curr"])
    att = plain_dataflash(path, "ATT", ["Roll", "Pitch", "Yaw"])
    assert bat.shape[0] >= 8 and att.shape[0] >= 20
    for signal, col, ref in (("voltage_V", 1, bat), ("current_A", 2, bat)):
        t, v = series(res, signal)
        np.testing.assert_allclose(t, ref[:, 0], atol=1e-6)
        np.testing.assert_allclose(v, ref[:, col], atol=1e-6)
    for signal, col in (("roll_rad", 1), ("pitch_rad", 2), ("yaw_rad", 3)):
        t, v = series(res, signal)
        np.testing.assert_allclose(t, att[:, 0], atol=1e-6)
        np.testing.assert_allclose(v, np.radians(att[:, col]), atol=1e-6)


def parse_dump(path, mtype):
    """Records of ``mtype`` in pymavlink's text dump: ``TYPE {Field : value, ...}`` lines."""
    rec = re.compile(r": " + mtype + r" \{(.*)\}$")
    out = []
    for line in path.read_text().splitlines():
        m = rec.search(line)
        if m:
            fields = dict(kv.split(" : ", 1) for kv in m.group(1).split(", "))
            out.append({k: float(v) for k, v in fields.items()})
    return out


def test_pymavlink_test_bin_matches_text_dump():
    path = FLIGHT / "pymavlink-test.BIN"
    dump = FLIGHT / "pymavlink-test.BIN.py3.dumped"
    res = read_dataflash(path)
    bat, att = parse_dump(dump, "BAT"), parse_dump(dump, "ATT")
    assert len(bat) == 8 and len(att) == 24
    t, v = series(res, "voltage_V")
    np.testing.assert_allclose(t, [r["TimeUS"] * 1e-6 for r in bat], atol=1e-6)
    np.testing.assert_allclose(v, [r["Volt"] for r in bat], rtol=1e-12)
    np.testing.assert_allclose(series(res, "current_A")[1], [r["Curr"] for r in bat], rtol=1e-12)
    for signal, field in (("roll_rad", "Roll"), ("pitch_rad", "Pitch"), ("yaw_rad", "Yaw")):
        np.testing.assert_allclose(series(res, signal)[1], np.radians([r[field] for r in att]), atol=1e-9)
    np.testing.assert_allclose(series(res, "heading_rad")[1], np.radians([r["Yaw"] for r in att]), atol=1e-9)


def test_truncated_real_dataflash_is_a_warning():
    res = read_dataflash(FLIGHT / "pymavlink-test.BIN")
    assert codes(res)["truncated"] == "warning"
    assert res.info["truncated"] is True
    assert not any(p.severity == "error" for p in res.problems)
    msg = next(p.message for p in res.problems if p.code == "truncated")
    assert "pymavlink-test.BIN" in msg and "65536" in msg


def test_dataflash_units_from_fmtu():
    res = read_dataflash(FLIGHT / "ardusub-small.BIN")
    # CTUN.CRt is an int16 in cm/s in ArduSub; FMTU says so and the reader converts to m/s
    assert res.info["units"]["climb_m_s"] == "cm/s"
    assert res.info["units"]["yaw_rad"] == "degheading"
    ctun = plain_dataflash(FLIGHT / "ardusub-small.BIN", "CTUN", ["CRt"])
    np.testing.assert_allclose(series(res, "climb_m_s")[1], ctun[:, 1] * 0.01, atol=1e-12)
    baro = plain_dataflash(FLIGHT / "ardusub-small.BIN", "BARO", ["Alt"])
    np.testing.assert_allclose(series(res, "altitude_m")[1], baro[:, 1], atol=1e-9)


@pytest.mark.parametrize("name, topics", [
    ("rosbag2-cdr_test_0.mcap", ["/array_topic", "/test_topic"]),
    ("rosbag2-test_bag_for_seek_0.mcap", ["topic1"]),
])
def test_ros2_bags_without_flight_topics_are_rejected(name, topics):
    with pytest.raises(LogRejected) as err:
        read_mcap(MCAP / name)
    assert codes(err.value) == {"no_flight_signals": "error"}
    msg = str(err.value)
    assert "no flight signals found; channels/messages present:" in msg
    assert name in msg
    for topic in topics:
        assert topic in msg


def test_dataflash_instance_selection():
    """ardusub-small.BIN has two barometers (BARO.I = 0, 1): instance 0 by default, 1 on request."""
    path = FLIGHT / "ardusub-small.BIN"
    default = read_dataflash(path)
    other = read_dataflash(path, signals={"altitude": {"source": "BARO.Alt", "instance": 1}})
    from_reader = import_dfreader().DFReader_binary(str(path))
    ref = {0: [], 1: []}
    while (m := from_reader.recv_match(type="BARO")) is not None:
        ref[m.I].append(m.Alt)
    from_reader.close()
    assert len(ref[0]) == len(ref[1]) > 100
    np.testing.assert_allclose(series(default, "altitude_m")[1], ref[0])
    np.testing.assert_allclose(series(other, "altitude_m")[1], ref[1])
    assert not np.allclose(ref[0], ref[1])


def test_tlog_host_clock_bursts_keep_newest():
    """VFR_HUD has no vehicle time: of messages sharing one host timestamp the newest is kept."""
    path = FLIGHT / "ardusub-small.tlog"
    log = import_mavutil().mavlogfile(str(path), robust_parsing=True)
    hud = []
    try:
        while (m := log.recv_msg()) is not None:
            if m.get_type() == "VFR_HUD":
                hud.append((m._timestamp, m.airspeed, m.alt))
    finally:
        log.close()
    host = np.array([h[0] for h in hud])
    newest = np.append(host[1:] != host[:-1], True)
    assert 0 < (~newest).sum() < host.size // 2
    res = read_tlog(path)
    bursts = [p for p in res.problems if p.code == "host_clock_bursts"]
    assert len(bursts) == 1 and bursts[0].severity == "info" and "VFR_HUD" in bursts[0].message
    assert f"{int((~newest).sum())} of {host.size}" in bursts[0].message
    t, alt = series(res, "altitude_m")
    np.testing.assert_allclose(alt, np.array([h[2] for h in hud])[newest], atol=1e-6)
    np.testing.assert_allclose(t + res.info["clock"]["host_offset_s"], host[newest], atol=1e-6)
