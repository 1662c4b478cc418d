"""Flight readers on damaged and awkward input, generated in tmp_path."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.exceptions import LogRejected
from fwav_ident.io.dataflash import read_dataflash
from fwav_ident.io.mavlink import read_tlog, scan_framing
from fwav_ident.io.mcap_reader import read_mcap
from fwav_ident.io.mcap_writer import write_mcap_json
from fwav_ident.io.tlog_writer import write_tlog

N = 200
HOST0 = 1.7e9


def small_tlog(path, n=N):
    """ATTITUDE (with time_boot_ms), VFR_HUD and BATTERY_STATUS at 50 Hz."""
    recs = []
    for k in range(n):
        t = 5.0 + 0.02 * k
        host = HOST0 + t + 0.03
        recs.append((host, "ATTITUDE", dict(time_boot_ms=int(round(t * 1e3)), roll=0.01 * k, pitch=0.1,
                                            yaw=0.2, rollspeed=0.0, pitchspeed=0.0, yawspeed=0.0)))
        recs.append((host + 1e-4, "VFR_HUD", dict(airspeed=5.0, groundspeed=4.0 + 0.001 * k, heading=90,
                                                  throttle=50, alt=10.0, climb=0.0)))
        recs.append((host + 2e-4, "BATTERY_STATUS", dict(
            id=0, battery_function=0, type=1, temperature=0, voltages=[4000, 3900] + [65535] * 8,
            current_battery=340, current_consumed=-1, energy_consumed=-1, battery_remaining=-1)))
    write_tlog(path, recs)
    return path


def count(result, signal):
    return int((result.table["signal"] == signal).sum())


def values(result, signal):
    return result.table.loc[result.table["signal"] == signal, "value"].to_numpy()


def problem(result_or_exc, code, severity=None):
    matches = [p for p in result_or_exc.problems
               if p.code == code and severity in (None, p.severity)]
    assert matches, f"no {code} in {[p.code for p in result_or_exc.problems]}"
    return matches[0]


def test_clean_small_tlog_reads_without_problems(tmp_path):
    res = read_tlog(small_tlog(tmp_path / "ok.tlog"))
    assert count(res, "roll_rad") == N and count(res, "voltage_V") == N
    assert [p.code for p in res.problems] == ["missing_signals"]
    np.testing.assert_allclose(values(res, "voltage_V"), 7.9)
    np.testing.assert_allclose(values(res, "current_A"), 3.4)
    np.testing.assert_allclose(values(res, "heading_rad"), np.pi / 2)
    # VFR_HUD carries only the host time: moved onto time_boot_ms by the median offset
    t_hud = res.table.loc[res.table["signal"] == "airspeed_m_s", "time_s"].to_numpy()
    np.testing.assert_allclose(t_hud, 5.0 + 0.02 * np.arange(N) + 1e-4, atol=2e-6)


def test_tlog_truncated_mid_packet_keeps_data(tmp_path):
    path = small_tlog(tmp_path / "cut.tlog")
    data = path.read_bytes()
    path.write_bytes(data[:-25])
    res = read_tlog(path)
    p = problem(res, "truncated")
    assert p.severity == "warning" and str(path) in p.message and "expected" in p.message
    assert res.info["truncated"] is True
    assert count(res, "roll_rad") == N and count(res, "voltage_V") == N - 1


def test_tlog_corrupted_crc_counted(tmp_path):
    path = small_tlog(tmp_path / "crc.tlog")
    data = bytearray(path.read_bytes())
    frames = scan_framing(bytes(data))["offsets"]
    hit = 0
    for k in range(30, 150, 20):   # corrupt the CRC of six ATTITUDE packets (every third frame)
        ofs = frames[3 * k]
        end = frames[3 * k + 1]
        data[end - 1] ^= 0xFF
        data[end - 2] ^= 0x5A
        hit += 1
        assert data[ofs + 8] == 0xFD
    path.write_bytes(bytes(data))
    res = read_tlog(path)
    assert res.info["bad_packets"] == hit
    p = problem(res, "bad_packets")
    assert p.severity == "warning" and f"{hit} corrupt packets" in p.message and str(path) in p.message
    assert "expected" in p.message and "CRC" in p.message
    assert count(res, "roll_rad") == N - hit
    assert count(res, "voltage_V") == N


@pytest.mark.parametrize("suffix, reader", [(".bin", read_dataflash), (".BIN", read_dataflash),
                                            (".tlog", read_tlog), (".mcap", read_mcap)])
def test_zero_byte_file_is_empty_file_error(tmp_path, suffix, reader):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(LogRejected) as err:
        reader(path)
    p = problem(err.value, "empty_file")
    assert p.severity == "error" and str(path) in p.message and "expected" in p.message


@pytest.mark.parametrize("suffix, reader", [(".bin", read_dataflash), (".tlog", read_tlog),
                                            (".mcap", read_mcap)])
def test_random_garbage_is_unreadable(tmp_path, rng, suffix, reader):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(rng.integers(0, 256, 20000, dtype=np.uint8).tobytes())
    with pytest.raises(LogRejected) as err:
        reader(path)
    p = problem(err.value, "unreadable")
    assert p.severity == "error" and str(path) in p.message and "expected" in p.message


def test_missing_file_is_unreadable(tmp_path):
    with pytest.raises(LogRejected) as err:
        read_tlog(tmp_path / "nope.tlog")
    assert problem(err.value, "unreadable").severity == "error"


def json_channels(n=300, bad_every=0):
    battery = []
    for k in range(n):
        msg = {"voltage": 7.8 - 1e-4 * k, "current": 3.4}
        battery.append((10.0 + 0.01 * k, b"{voltage: oops" if bad_every and k % bad_every == 0 else msg))
    wing = [(10.0 + 0.01 * k, {"left": 0.4, "right": 0.38}) for k in range(n)]
    return {"/battery": battery, "/wing/plunge": wing}


def test_mcap_cut_before_footer_keeps_data(tmp_path):
    path = tmp_path / "cut.mcap"
    write_mcap_json(path, json_channels(), chunked=False)
    full = read_mcap(path)
    assert count(full, "voltage_V") == 300 and not full.info["truncated"]
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.6)])
    res = read_mcap(path)
    p = problem(res, "truncated")
    assert p.severity == "warning" and str(path) in p.message and "expected" in p.message
    assert 100 < count(res, "voltage_V") < 300
    np.testing.assert_allclose(values(res, "voltage_V"), values(full, "voltage_V")[: count(res, "voltage_V")])


def test_mcap_bad_json_counted(tmp_path):
    path = tmp_path / "badjson.mcap"
    write_mcap_json(path, json_channels(bad_every=10))
    res = read_mcap(path)
    p = problem(res, "undecodable_messages")
    assert p.severity == "warning" and "30 of 300" in p.message and "/battery" in p.message
    assert res.info["undecodable_messages"] == {"/battery": 30}
    assert count(res, "voltage_V") == 270 and count(res, "plunge_left_rad") == 300


def test_mcap_nothing_decodable_is_error(tmp_path):
    path = tmp_path / "allbad.mcap"
    write_mcap_json(path, {"/battery": [(1.0 + 0.1 * k, b"not json") for k in range(20)]})
    with pytest.raises(LogRejected) as err:
        read_mcap(path)
    assert problem(err.value, "undecodable_messages", "warning")
    p = problem(err.value, "undecodable_messages", "error")
    assert p.severity == "error" and str(path) in p.message and "expected" in p.message


@pytest.mark.parametrize("parts", [("bin", "my flight.tlog"), ("bin", "tcp:localhost:5760 f.tlog")])
def test_paths_with_bin_spaces_and_colons_are_read_not_executed(tmp_path, parts):
    path = tmp_path.joinpath(*parts)
    path.parent.mkdir()
    small_tlog(path)
    path.chmod(0o755)   # mavlink_connection would try to execute an executable under /bin/
    res = read_tlog(path)
    assert count(res, "roll_rad") == N
    assert not any(p.severity == "error" for p in res.problems)


def test_override_source_missing_falls_back_with_warning(tmp_path):
    path = small_tlog(tmp_path / "ov.tlog")
    res = read_tlog(path, signals={"current": {"source": "BAT.Curr", "instance": 0, "scale": -1},
                                   "plunge_left": {"topic": "/wing", "field": "l", "unit": "deg"}})
    msgs = [p for p in res.problems if p.code == "override_source_missing"]
    assert len(msgs) == 2 and all(p.severity == "warning" for p in msgs)
    cur = next(p for p in msgs if "signals.current" in p.message)
    assert "BAT.Curr" in cur.message and str(path) in cur.message and "BATTERY_STATUS" in cur.message
    np.testing.assert_allclose(values(res, "current_A"), 3.4)   # default source, no scale


def test_override_used_when_present(tmp_path):
    path = small_tlog(tmp_path / "ov2.tlog")
    res = read_tlog(path, signals={"airspeed": {"source": "VFR_HUD.groundspeed", "scale": 2.0, "offset": 0.5}})
    assert not [p for p in res.problems if p.code == "override_source_missing"]
    np.testing.assert_allclose(values(res, "airspeed_m_s"), 2.0 * (4.0 + 0.001 * np.arange(N)) + 0.5, rtol=1e-6)


def test_mcap_override_with_unit(tmp_path):
    path = tmp_path / "wing.mcap"
    write_mcap_json(path, {"/wing": [(1.0 + 0.01 * k, {"l": 20.0, "r": 10.0}) for k in range(50)]})
    res = read_mcap(path, signals={"plunge_left": {"topic": "/wing", "field": "l", "unit": "deg"},
                                   "current": {"source": "BAT.Curr"}})
    np.testing.assert_allclose(values(res, "plunge_left_rad"), np.radians(20.0))
    assert problem(res, "override_source_missing").severity == "warning"


def test_dataflash_override_missing_falls_back(realdata):
    path = realdata / "flight" / "ardusub-small.BIN"
    res = read_dataflash(path, signals={"airspeed": {"source": "VFR_HUD.groundspeed"},
                                        "current": {"source": "BAT.Curr", "instance": 0, "scale": -1}})
    p = problem(res, "override_source_missing")
    assert "VFR_HUD.groundspeed" in p.message and "ARSP.Airspeed" in p.message
    ref = read_dataflash(path)
    np.testing.assert_allclose(values(res, "current_A"), -values(ref, "current_A"))


def test_bad_override_key_is_error(tmp_path):
    path = small_tlog(tmp_path / "k.tlog")
    with pytest.raises(LogRejected) as err:
        read_tlog(path, signals={"airspeeed": {"source": "VFR_HUD.airspeed"}})
    p = problem(err.value, "bad_signal_override")
    assert "airspeeed" in p.message and "expected one of" in p.message


def test_override_with_unknown_field_is_error(tmp_path):
    path = small_tlog(tmp_path / "f.tlog")
    with pytest.raises(LogRejected) as err:
        read_tlog(path, signals={"airspeed": {"source": "VFR_HUD.airsped"}})
    p = problem(err.value, "unknown_field")
    assert "airsped" in p.message and "groundspeed" in p.message


BATTERY_STATE_MSGDEF = """std_msgs/Header header
float32 voltage
float32 temperature
float32 current
float32 charge
float32 capacity
float32 design_capacity
float32 percentage
uint8 power_supply_status
uint8 power_supply_health
uint8 power_supply_technology
bool present
float32[] cell_voltage
float32[] cell_temperature
string location
string serial_number
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""


def test_ros2_battery_state_current_negated(tmp_path):
    """ROS BatteryState reports discharge as negative current: the reader flips the sign."""
    from mcap_ros2.writer import Writer

    path = tmp_path / "ros2.mcap"
    with path.open("wb") as fh:
        writer = Writer(fh)
        schema = writer.register_msgdef("sensor_msgs/msg/BatteryState", BATTERY_STATE_MSGDEF)
        for k in range(40):
            t_ns = 2_000_000_000 + k * 50_000_000
            msg = {"header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": "bat"},
                   "voltage": 7.9 - 0.001 * k, "temperature": 25.0, "current": -3.25, "charge": 0.5,
                   "capacity": 0.85, "design_capacity": 0.85, "percentage": 0.6,
                   "power_supply_status": 2, "power_supply_health": 1, "power_supply_technology": 3,
                   "present": True, "cell_voltage": [3.95, 3.95], "cell_temperature": [],
                   "location": "", "serial_number": ""}
            writer.write_message("/battery", schema, msg, log_time=t_ns, publish_time=t_ns)
        writer.finish()
    res = read_mcap(path)
    t = res.table.loc[res.table["signal"] == "current_A", "time_s"].to_numpy()
    np.testing.assert_allclose(values(res, "current_A"), 3.25)
    np.testing.assert_allclose(values(res, "voltage_V"), 7.9 - 0.001 * np.arange(40), atol=1e-6)
    np.testing.assert_allclose(t, 2.0 + 0.05 * np.arange(40), atol=1e-9)
    assert res.info["channels"] == ["/battery"]


def test_tlog_junk_between_packets_counted(tmp_path, rng):
    """Bytes that are not packets (bad prefixes) are skipped, counted and reported."""
    path = small_tlog(tmp_path / "junk.tlog")
    data = path.read_bytes()
    frames = scan_framing(data)["offsets"]
    junk = rng.integers(0, 0xFD, 333, dtype=np.uint8).tobytes()   # no 0xFD/0xFE marker bytes
    path.write_bytes(data[: frames[300]] + junk + data[frames[300]:])
    res = read_tlog(path)
    assert res.info["bad_packets"] == 1
    p = problem(res, "bad_packets")
    assert p.severity == "warning" and "1 runs of bytes" in p.message
    assert count(res, "roll_rad") == N and count(res, "voltage_V") == N


def test_mcap_cut_inside_its_only_chunk_is_error(tmp_path):
    """A chunked MCAP cut inside its single chunk keeps nothing: truncated, as an error."""
    path = tmp_path / "onechunk.mcap"
    write_mcap_json(path, json_channels(), chunked=True)
    data = path.read_bytes()
    assert len(data) > 2000
    path.write_bytes(data[:200])   # magic, header, then the start of the compressed chunk
    with pytest.raises(LogRejected) as err:
        read_mcap(path)
    p = problem(err.value, "truncated", "error")
    assert str(path) in p.message and "nothing usable" in p.message and "expected" in p.message


def test_mcap_payload_shapes_json_loads_accepts_are_decoded_and_the_rest_counted(tmp_path):
    """The JSON fast path: whitespace, a BOM and UTF-16 still decode (as json.loads does); an
    array, two objects in one payload and a NUL after the object are undecodable."""
    good = [b'{"voltage": 8.0}', b' {"voltage": 8.1}\n', b'\xef\xbb\xbf{"voltage": 8.2}',
            '{"voltage": 8.3}'.encode("utf-16"), b'{"voltage":8.4}']
    bad = [b"[8.5]", b'{"voltage": 8.6},{"voltage": 8.7}', b'{"voltage": 8.8}\x00']
    payloads = (good + bad) * 5
    path = tmp_path / "shapes.mcap"
    write_mcap_json(path, {"/battery": [(1.0 + 0.1 * k, p) for k, p in enumerate(payloads)]})
    res = read_mcap(path)
    assert list(values(res, "voltage_V")) == [8.0, 8.1, 8.2, 8.3, 8.4] * 5
    assert res.info["undecodable_messages"] == {"/battery": 3 * 5}
