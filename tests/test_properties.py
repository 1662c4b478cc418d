"""Property-based tests (hypothesis) of the readers' contract and of run-id sanitising.

The contract (tests/fuzz_harness.py): whatever a log or sidecar holds, a reader returns a table or
raises ``LogRejected`` with a message and a code; no other exception, no hang, bounded memory.
Beside it, known-answer properties: a well-formed generated CSV round-trips its numbers, a misspelt
sidecar key is always rejected naming the key, and run ids are safe wildcard values.

Runs derandomised (the ``ci`` profile, the default) so CI is reproducible; set
``HYPOTHESIS_PROFILE=explore`` for a longer random search. Inputs of the shapes already known to
break the contract are pinned as explicit cases in tests/test_fuzz_regressions.py, so the searches
here stay inside sizes (nesting, length) that run quickly.
"""

from __future__ import annotations

import os
import re
import string
from pathlib import Path

import numpy as np
import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from fuzz_harness import SPLIT, check, prepare_environment, seeds  # noqa: E402

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
    ],
)
settings.register_profile(
    "explore",
    max_examples=1000,
    deadline=None,
    suppress_health_check=[
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
    ],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

prepare_environment()


@pytest.fixture
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("prop")


# ------------------------------------------------------------------------------ mutation strategy
@st.composite
def mutated(draw, pool: list[bytes]) -> bytes:
    """A seed with 1-6 random edits: flip, insert, delete, truncate, duplicate or splice."""
    data = bytearray(draw(st.sampled_from(pool)))
    for _ in range(draw(st.integers(1, 6))):
        op = draw(
            st.sampled_from(["flip", "insert", "delete", "truncate", "dup", "splice", "magic"])
        )
        n = len(data)
        at = draw(st.integers(0, max(n - 1, 0)))
        if op == "flip" and n:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=32))
        elif op == "delete" and n:
            del data[at : at + draw(st.integers(1, 64))]
        elif op == "truncate":
            del data[at:]
        elif op == "dup" and n:
            data[at:at] = data[at : at + draw(st.integers(1, 256))]
        elif op == "splice":
            other = draw(st.sampled_from(pool))
            cut = draw(st.integers(0, len(other)))
            data[at:] = other[cut:]
        elif op == "magic":
            data[at:at] = draw(
                st.sampled_from(
                    [
                        b"\xff\xff\xff\xff",
                        b"\x00" * 8,
                        b"\x7f\xff\xff\xff",
                        b"\x80\x00\x00\x00",
                        b"nan",
                        b"-inf",
                        b"1e308",
                        b"\r\n",
                        b'"',
                        b"\xef\xbb\xbf",
                        b"\xfd",
                        b"\xa3\x95",
                    ]
                )
            )
    return bytes(data)


SEEDS = {name: seeds(name) for name in ("csv", "csv_sidecar", "sidecar", "tlog", "bin", "mcap")}


@pytest.mark.parametrize("target", ["csv", "csv_sidecar", "sidecar", "tlog", "bin", "mcap"])
def test_every_seed_is_read_within_the_contract(target, scratch):
    outcomes = [check(target, s, scratch / f"{target}{k}") for k, s in enumerate(SEEDS[target])]
    # the shipped and real logs are good logs: at least one seed of each reader is accepted
    assert "accepted" in outcomes, outcomes


@pytest.mark.parametrize("target", ["csv", "csv_sidecar", "sidecar", "tlog", "bin", "mcap"])
def test_mutated_seeds_only_ever_give_a_rejection(target, scratch):
    @settings(max_examples=int(os.environ.get("FWAV_PROPERTY_EXAMPLES", "30")))
    @given(data=mutated(SEEDS[target]))
    def prop(data):
        check(target, data, scratch)

    prop()


# ----------------------------------------------------------------------------- CSV, generated
NUMERIC = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(
        [
            "nan",
            "NaN",
            "inf",
            "-inf",
            "",
            "n/a",
            "NA",
            "-",
            "0x1A",
            "1,5",
            "1e308",
            "--1",
            "1.2.3",
            " 3.1",
            "+",
            "∞",
            "1e-400",
        ]
    ),
    st.text(alphabet=string.printable.replace("\n", "").replace("\r", ""), max_size=6),
)
HEADERS = st.one_of(
    st.sampled_from(
        ["time_s", "voltage_V", "current_A", "temperature_C", "Time (ms)", "timestamp", "x", ""]
    ),
    st.text(max_size=8).filter(lambda s: "\n" not in s and "\r" not in s),
)


@st.composite
def csv_files(draw) -> bytes:
    header = draw(st.lists(HEADERS, min_size=0, max_size=6))
    if draw(st.booleans()):
        header = ["time_s", "voltage_V", "current_A"] + header[:2]
    delim = draw(st.sampled_from([",", ",", ";", "\t", " "]))
    eol = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    width = len(header)
    rows = draw(
        st.lists(st.lists(NUMERIC, min_size=max(width - 1, 0), max_size=width + 1), max_size=40)
    )
    lines = [f"# {draw(st.text(max_size=20))}" for _ in range(draw(st.integers(0, 2)))]
    lines += [delim.join(header)] + [delim.join(r) for r in rows]
    text = eol.join(lines) + draw(st.sampled_from([eol, ""]))
    data = text.encode("utf-8", errors="surrogatepass")
    if draw(st.booleans()):
        data = b"\xef\xbb\xbf" + data
    return data


@given(data=csv_files())
def test_generated_csv_only_ever_gives_a_table_or_a_rejection(data, scratch):
    try:
        data.decode("utf-8")
    except (
        UnicodeDecodeError
    ):  # lone surrogates from st.text: still a valid test of undecodable bytes
        pass
    check("csv", data, scratch)


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(300, 600), eol=st.sampled_from(["\n", "\r\n"]))
def test_a_well_formed_discharge_csv_round_trips_its_numbers(seed, n, eol, scratch):
    from fuzz_harness import DISCHARGE_SIDECAR, _write
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    rng = np.random.default_rng(seed)
    dt, v, i = rng.uniform(0.5, 2.0, n), rng.uniform(6.0, 8.4, n), rng.uniform(0.1, 5.0, n)
    t = np.cumsum(dt)
    body = eol.join(
        f"{float(a)!r},{float(b)!r},{float(c)!r}" for a, b, c in zip(t, v, i, strict=True)
    )
    log = _write(
        scratch,
        "discharge",
        "ok.csv",
        f"time_s,voltage_V,current_A{eol}{body}{eol}".encode(),
        DISCHARGE_SIDECAR,
    )
    meta, _, _ = load_sidecar(log, "discharge", {})
    res = read_csv_log(log, "discharge", meta)
    assert [p for p in res.problems if p.severity == "error"] == []
    np.testing.assert_allclose(res.table["time_s"], t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(res.table["voltage_V"], v, rtol=1e-15, atol=0)
    np.testing.assert_allclose(res.table["current_A"], i, rtol=1e-15, atol=0)


_NOT_A_NUMBER = st.text(alphabet=string.ascii_letters + "/-#?*", min_size=1, max_size=6).filter(
    lambda s: (
        s.lower().lstrip("+-") not in ("nan", "inf", "infinity") and not s.strip("+-").isdigit()
    )
)


@example(token="n/a", row=5)
@given(token=_NOT_A_NUMBER, row=st.integers(0, 299))
def test_text_in_a_numeric_column_rejects_naming_line_and_column(token, row, scratch):
    from fuzz_harness import DISCHARGE_SIDECAR, _write

    lines = [f"{0.5 * k!r},{8.0 - 0.001 * k!r},0.37" for k in range(300)]
    lines[row] = f"{0.5 * row!r},{token},0.37"
    _write(
        scratch,
        "discharge",
        "txt.csv",
        ("time_s,voltage_V,current_A\n" + "\n".join(lines) + "\n").encode(),
        DISCHARGE_SIDECAR,
    )
    from fwav_ident.exceptions import LogRejected
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    log = scratch / "discharge" / "txt.csv"
    meta, _, _ = load_sidecar(log, "discharge", {})
    with pytest.raises(LogRejected) as err:
        read_csv_log(log, "discharge", meta)
    assert f"line {row + 2}" in str(err.value) and "voltage_V" in str(err.value)


# ---------------------------------------------------------------------------------- sidecar
_KEYS = [
    "kind",
    "battery",
    "type",
    "cells_series",
    "capacity_mAh",
    "columns",
    "csv",
    "servo",
    "model",
    "load",
    "name",
    "signals",
    "vehicle",
    "mass_kg",
    "use",
    "start_s",
    "end_s",
    "exclude",
    "reason",
    "notes",
    "recorded",
    "encoder",
    "counts_per_rev",
    "unit",
    "scale",
    "delimiter",
    "names",
]
_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(),
    st.text(max_size=12),
    st.sampled_from(["discharge", "flight", "mA", "V", "2026-01-01"]),
)
_YAML_DATA = st.recursive(
    _SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(
            st.one_of(st.sampled_from(_KEYS), st.text(max_size=6), st.integers()), inner, max_size=5
        ),
    ),
    max_leaves=25,
)


@given(kind_byte=st.integers(0, 4), data=_YAML_DATA, flow=st.booleans())
def test_generated_sidecars_only_ever_give_metadata_or_a_rejection(kind_byte, data, flow, scratch):
    text = yaml.safe_dump(data, default_flow_style=flow, allow_unicode=True)
    check("sidecar", bytes([kind_byte]) + text.encode("utf-8", errors="surrogatepass"), scratch)


@given(
    key=st.text(alphabet=string.ascii_lowercase + "_", min_size=1, max_size=12).filter(
        lambda k: (
            k
            not in {
                "kind",
                "battery",
                "columns",
                "csv",
                "use",
                "exclude",
                "notes",
                "recorded",
                "rig",
                "operator",
                "synthetic",
                "defaults",
                "ambient",
                "temperature_C",
            }
        )
    )
)
def test_a_misspelt_sidecar_key_is_always_rejected_naming_it(key, scratch):
    from fuzz_harness import DISCHARGE_SIDECAR, _write
    from fwav_ident.exceptions import LogRejected
    from fwav_ident.io.sidecar import load_sidecar, schema_for

    if key in schema_for("discharge").get("properties", {}) or not isinstance(
        next(iter(yaml.safe_load(f"{key}: 1"))), str
    ):
        return  # a real key, or a YAML scalar (true, null, ...) rather than a key name
    log = _write(scratch, "discharge", "k.csv", b"", DISCHARGE_SIDECAR + f"{key}: 1\n")
    with pytest.raises(LogRejected) as err:
        load_sidecar(log, "discharge", {})
    codes = {p.code for p in err.value.problems}
    assert "unknown_key" in codes and key in str(err.value)


# ----------------------------------------------------------------------------------- run ids
_ID = re.compile(r"[A-Za-z0-9._-]+")
_HASHED = re.compile(r".{1,40}_[0-9a-f]{8}")
_NAMES = st.text(min_size=1, max_size=300).filter(
    lambda s: "/" not in s and "\x00" not in s and s not in (".", "..")
)


@given(
    name=_NAMES,
    kind=st.sampled_from(["discharge", "dynamometer", "flight"]),
    ext=st.sampled_from([".csv", ".tlog", ".bin", ".BIN", ".mcap"]),
)
def test_a_run_id_only_holds_the_wildcard_characters(name, kind, ext):
    from fwav_ident.pipeline.discover import run_id_for

    rid = run_id_for(kind, Path(name + ext))
    assert _ID.fullmatch(rid), (name, rid)
    assert rid == run_id_for(kind, Path(name + ext))  # deterministic
    if kind == "flight" and not _HASHED.fullmatch(rid):
        assert rid.endswith("_" + ext[1:].lower())  # unless shortened with the hash (section 1)


@example(name="电池放电试验数据二〇二六年十二月十七日第一回目")
@example(name="a" * 240)
@example(name="fz_wildcard_{run_id}")
@given(name=_NAMES)
def test_a_run_id_is_short_and_readable_or_hashed(name):
    from fwav_ident.pipeline.discover import run_id_for

    rid = run_id_for("discharge", Path(name + ".csv"))
    assert _ID.fullmatch(rid)
    assert len(rid) <= 80, rid
    assert sum(c.isalnum() for c in rid) >= 3, rid
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    if len(stem) > 80 or sum(c.isalnum() for c in stem) < 3 or re.search(r"(.)\1{7}", stem):
        assert re.fullmatch(r".{1,40}_[0-9a-f]{8}", rid), (name, rid)


def test_the_split_marker_is_not_in_any_seed():
    assert all(SPLIT not in s for name in ("csv", "tlog", "bin", "mcap") for s in SEEDS[name])


def _loads_verdict(data: bytes):
    """What the MCAP reader made of one JSON payload before its fast path: the object or None."""
    import json

    try:
        obj = json.loads(data)
    except Exception:  # noqa: BLE001 - any failure: undecodable
        return None
    return obj if isinstance(obj, dict) else None


_JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=8),
    lambda inner: (st.lists(inner, max_size=3)
                   | st.dictionaries(st.text(max_size=5), inner, max_size=3)),
    max_leaves=8,
)


def _payloads():
    import json

    encoded = _JSON_VALUES.flatmap(lambda v: st.sampled_from([
        json.dumps(v).encode(),
        json.dumps(v, ensure_ascii=False).encode(),
        (" " + json.dumps(v) + "\n").encode(),
        b"\xef\xbb\xbf" + json.dumps(v).encode(),
        json.dumps(v).encode("utf-16"),
        json.dumps(v).encode("utf-16-le"),
        json.dumps(v).encode("utf-32-be"),
        json.dumps(v).encode() + b",{}",
    ]))
    return encoded | st.binary(max_size=40)


@example(payloads=[b'{"a":1}', b'{"a":"\\ud800"}', b'{"a":1},{"b":2}', b'{"a":NaN}', b"[1]",
                   b'{"a":1}\x00', b'\xed\xa0\x80', b'{"\xed\xa0\x80":1}', b"", b" {}", b"1\x00"])
@given(payloads=st.lists(_payloads(), max_size=6))
def test_the_mcap_json_fast_path_gives_json_loads_verdicts(payloads):
    from fwav_ident.io.mcap_reader import _json_objects

    times = list(range(len(payloads)))
    kept, objs, bad = _json_objects(times, payloads)
    verdicts = map(_loads_verdict, payloads)
    want = [(t, o) for t, o in zip(times, verdicts, strict=True) if o is not None]
    assert kept == [t for t, _ in want]
    assert bad == len(payloads) - len(want)
    same = [_json_equal(a, b) for a, (_, b) in zip(objs, want, strict=True)]
    assert all(same), (payloads, objs, want)
    assert all(type(o) is dict for o in objs)


def _json_equal(a, b) -> bool:
    """Equality of decoded JSON, NaN equal to NaN and types compared (1 is not 1.0 nor True)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return a == b or (a != a and b != b)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_json_equal(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_json_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b
