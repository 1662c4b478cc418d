"""A hostile lab: a generated corpus of malformed inputs made from the shipped logs (not collected).

:func:`build` writes, under a project's ``raw_data/``, a few good logs (kept as they ship, and good
copies under awkward names) and at least 150 malformed inputs of the kinds a lab produces: text
and non-physical values in numeric columns, broken structure and encodings, broken sidecars,
hostile file names, non-regular entries (links, FIFOs, folders named like logs), damaged flight
logs. Each :class:`Case` says what the contract (docs/data-contract.md sections 1, 3 and 5)
expects of it; ``today`` carries the reason when the current code does otherwise (a strict xfail in
tests/test_corpus_workflow.py naming the remaining defect).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
REALDATA = TESTS / "data" / "realdata"
SHIPPED = REPO / "raw_data"

#: The discharge log most defects are made from (5 600 lines, mapped columns, group
#: example-turnigy-2s-370 shared with the good logs, so no group loses all its members).
BASE = "example-turnigy-2s-370_flap-4.5A"
#: Good shipped logs copied as they are (their per-run fits must exist).
GOOD = {
    "discharge": ["example-turnigy-2s-370_flap-2.0A", "example-turnigy-2s-370_flap-3.2A", BASE],
    "dynamometer": [
        "example-s9352hv_6V0",
        "example-s9352hv_6V6",
        "example-s9352hv_7V4",
        "example-s9352hv_8V2",
    ],
    "geartrain_sweep": ["example-s9352hv_sweep"],
}


@dataclass(frozen=True)
class Case:
    """One corpus entry.

    ``expect``: ``accepted`` (and fitted, for a CSV kind), ``rejected`` (with a reason, no
    ``reader_crash``), ``flagged`` (rejected, or accepted with a warning listed), ``ignored``,
    ``excluded``, ``absent`` (skipped silently: no row) or ``any`` (accepted or rejected, never a
    crash). ``today``: why the current code fails the expectation (None when it meets it).
    """

    path: str  # relative to raw_data/
    expect: str
    defect: str
    today: str | None = None


def _lines(kind: str, stem: str) -> list[str]:
    return (SHIPPED / kind / f"{stem}.csv").read_text(encoding="utf-8").splitlines()


def _side(kind: str, stem: str) -> str:
    return (SHIPPED / kind / f"{stem}.yaml").read_text(encoding="utf-8")


def build(raw: Path, outside: Path) -> list[Case]:
    """Write the corpus under ``raw`` (``raw_data/``); ``outside`` is a folder beside it for link
    targets."""
    cases: list[Case] = []
    for kind, stems in GOOD.items():
        (raw / kind).mkdir(parents=True, exist_ok=True)
        for stem in stems:
            for ext in (".csv", ".yaml"):
                shutil.copy(SHIPPED / kind / f"{stem}{ext}", raw / kind / f"{stem}{ext}")
            cases.append(Case(f"{kind}/{stem}.csv", "accepted", "shipped good log"))
    (raw / "flight").mkdir(parents=True, exist_ok=True)
    d = raw / "discharge"
    base_lines = _lines("discharge", BASE)
    base_side = _side("discharge", BASE)
    header_at = next(i for i, line in enumerate(base_lines) if not line.startswith("#"))
    first = header_at + 1
    n = len(base_lines)

    def csv(
        name: str,
        lines: list[str] | bytes,
        expect: str,
        defect: str,
        today: str | None = None,
        side: str | bytes | None = base_side,
    ) -> None:
        p = d / f"{name}.csv"
        p.write_bytes(
            lines if isinstance(lines, bytes) else ("\n".join(lines) + "\n").encode("utf-8")
        )
        if side is not None:
            p.with_suffix(".yaml").write_bytes(
                side.encode("utf-8") if isinstance(side, str) else side
            )
        cases.append(Case(f"discharge/{name}.csv", expect, defect, today))

    def with_cell(row: int, col: int, token: str) -> list[str]:
        out = list(base_lines)
        cells = out[row].split(",")
        cells[col] = token
        out[row] = ",".join(cells)
        return out

    # A. text in a numeric column (two places each): only nan, NaN, inf, -inf and "" are values
    bad_tokens = [
        "oops",
        "abc",
        "0x1A",
        "1,5",
        "--1",
        "1.2.3",
        "1e",
        "#REF!",
        "?",
        "TRUE",
        "12V",
        "O.5",
    ]
    na_tokens = ["n/a", "NA", "N/A", "NULL", "null", "#N/A", "None", "-nan"]
    for k, tok in enumerate(bad_tokens + na_tokens):
        for where, row in (("mid", n // 2), ("first", first)):
            csv(
                f"tok{k:02d}_{where}",
                with_cell(row, 1 + (k % 2), tok),
                "rejected",
                f"{tok!r} in a numeric column ({where} row)",
            )
    # B. structure and encoding
    csv("empty", b"", "rejected", "empty file")
    csv("header_only", base_lines[:first], "rejected", "header and no data")
    csv("one_row", base_lines[: first + 1], "rejected", "a single sample")
    csv(
        "comments_only",
        [ln for ln in base_lines if ln.startswith("#")],
        "rejected",
        "only comments",
    )
    rng = np.random.default_rng(20261217)
    for k in range(3):
        csv(f"garbage{k}", rng.bytes(2000 * (k + 1)), "rejected", "random bytes")
    csv("nul_bytes", b"\x00" * 4096, "rejected", "NUL bytes")
    csv(
        "utf16",
        ("\n".join(base_lines) + "\n").encode("utf-16"),
        "rejected",
        "UTF-16 without csv.encoding",
    )
    latin = list(base_lines)
    latin[n // 3] = latin[n // 3] + "\udcff"
    csv(
        "latin1_byte",
        "\n".join(latin).encode("utf-8", errors="surrogateescape") + b"\n",
        "rejected",
        "a byte that is not UTF-8",
    )
    csv(
        "semicolons",
        [ln.replace(",", ";") for ln in base_lines],
        "rejected",
        "';' without csv.delimiter",
    )
    csv("crlf", ("\r\n".join(base_lines) + "\r\n").encode(), "accepted", "CRLF line ends")
    csv(
        "bom",
        b"\xef\xbb\xbf" + ("\n".join(base_lines) + "\n").encode(),
        "accepted",
        "byte-order mark",
    )
    csv("blank_tail", base_lines + ["", "", ""], "accepted", "blank lines at the end")
    for k, frac in enumerate((0.3, 0.6, 0.95)):
        text = ("\n".join(base_lines) + "\n").encode()
        csv(
            f"truncated{k}", text[: int(len(text) * frac) + 3], "any", f"cut mid-line at {frac:.0%}"
        )
    short = list(base_lines)
    short[n // 2] = ",".join(short[n // 2].split(",")[:-1])
    csv("row_missing_field", short, "rejected", "a row missing its last field")
    extra = list(base_lines)
    extra[n // 2] += ",1"
    csv("row_extra_field", extra, "rejected", "a row with an extra field")
    dup = list(base_lines)
    dup[header_at] = dup[header_at] + "," + dup[header_at].split(",")[1]
    dup[first:] = [ln + "," + ln.split(",")[1] for ln in dup[first:]]
    csv("dup_header", dup, "rejected", "a duplicated column header")
    csv(
        "header_twice",
        base_lines[: n // 2] + [base_lines[header_at]] + base_lines[n // 2 :],
        "rejected",
        "the header repeated mid-file",
    )
    back = list(base_lines)
    back[n // 2], back[n // 2 + 400] = back[n // 2 + 400], back[n // 2]
    csv("time_backwards", back, "rejected", "time running backwards")
    const = [base_lines[header_at]] + [
        "0," + ",".join(ln.split(",")[1:]) for ln in base_lines[first:]
    ]
    csv("time_constant", base_lines[:header_at] + const, "rejected", "a constant time column")
    dupt = list(base_lines)
    for r in range(first + 10, n - 10, 20):
        dupt[r] = dupt[r - 1]
    csv("dup_timestamps", dupt, "rejected", "5 % duplicated timestamps")
    nanrun = list(base_lines)
    for r in range(n // 2, n // 2 + 400):
        cells = nanrun[r].split(",")
        cells[1] = "nan"
        nanrun[r] = ",".join(cells)
    csv("nan_run_long", nanrun, "rejected", "400 NaN samples in a row")
    csv("nan_one", with_cell(n // 2, 1, "nan"), "accepted", "one NaN sample (a warning)")
    huge = list(base_lines)
    for r in rng.choice(np.arange(first, n), size=(n - first) // 50, replace=False):
        cells = huge[r].split(",")
        cells[1] = "1e308"
        huge[r] = ",".join(cells)
    csv("volts_1e308", huge, "flagged", "1e308 in 2 % of the voltage column")
    neg = [
        base_lines[i]
        if i < first
        else ",".join([c if j != 1 else "-" + c for j, c in enumerate(base_lines[i].split(","))])
        for i in range(n)
    ]
    csv(
        "volts_negative",
        neg,
        "flagged",
        "a negative pack voltage throughout (config qc.plausible.discharge.voltage_V: [0, 60])",
    )
    csv("one_column", [ln.split(",")[0] for ln in base_lines], "rejected", "only the time column")
    csv("no_header", base_lines[first:], "rejected", "no header row")

    # C. sidecars (a good CSV copy with a broken sidecar)
    good = base_lines

    def side(
        name: str, text: str | bytes | None, expect: str, defect: str, today: str | None = None
    ):
        csv(name, good, expect, defect, today, side=text)

    side("sc_missing", None, "rejected", "no sidecar (the defaults lack battery)")
    side("sc_empty", "", "rejected", "an empty sidecar")
    side("sc_syntax1", base_side + "columns: [unclosed\n", "rejected", "YAML syntax error")
    side("sc_syntax2", "kind: discharge\n  battery: {type: x\n", "rejected", "YAML syntax error")
    side("sc_syntax3", base_side.replace(":", "", 1), "rejected", "a missing colon")
    side("sc_tabs", base_side.replace("  ", "\t"), "rejected", "tab indentation")
    side("sc_unknown1", base_side + "operater: me\n", "rejected", "a misspelt top-level key")
    side(
        "sc_unknown2",
        base_side.replace("capacity_mAh", "capacity_mah"),
        "rejected",
        "a misspelt nested key",
    )
    side("sc_unknown3", base_side + "colums: {}\n", "rejected", "a misspelt block")
    side(
        "sc_type1",
        base_side.replace("cells_series: 2", "cells_series: two"),
        "rejected",
        "text for an integer",
    )
    side(
        "sc_type2",
        base_side.replace("capacity_mAh: 370.0", "capacity_mAh: [370]"),
        "rejected",
        "a list for a number",
    )
    side(
        "sc_type3",
        base_side.replace("kind: discharge", "kind: [discharge]"),
        "rejected",
        "a list for the kind",
    )
    side(
        "sc_kind",
        base_side.replace("kind: discharge", "kind: dynamometer"),
        "rejected",
        "the wrong kind",
    )
    side("sc_dupkey", base_side + "kind: discharge\n", "rejected", "a duplicated key")
    side(
        "sc_pytag",
        base_side + "notes: !!python/object/apply:os.system ['true']\n",
        "rejected",
        "a Python tag",
    )
    side("sc_list", "- kind: discharge\n", "rejected", "a list, not a mapping")
    side("sc_binary", rng.bytes(600), "rejected", "random bytes")
    side(
        "sc_latin1",
        base_side.encode("utf-8") + b"notes: caf\xe9\n",
        "rejected",
        "a byte that is not UTF-8",
    )
    side("sc_rot13", base_side + "csv: {encoding: rot13}\n", "rejected", "csv.encoding rot13")
    side(
        "sc_badcodec",
        base_side + "csv: {encoding: no-such-codec}\n",
        "rejected",
        "an unknown encoding",
    )
    side(
        "sc_delim", base_side + "csv: {delimiter: ';'}\n", "rejected", "a wrong declared delimiter"
    )
    side(
        "sc_cells_1e308",
        base_side.replace("cells_series: 2", "cells_series: 1.0e+308"),
        "rejected",
        "cells_series 1e308",
    )
    side(
        "sc_capacity_neg",
        base_side.replace("capacity_mAh: 370.0", "capacity_mAh: -370"),
        "rejected",
        "a negative capacity",
    )
    side(
        "sc_exclude",
        base_side + "exclude: {reason: bench leak}\n",
        "excluded",
        "excluded in its sidecar",
    )
    side(
        "sc_use_empty",
        base_side + "use: {start_s: 1.0e+6, end_s: 2.0e+6}\n",
        "rejected",
        "a use window with no samples",
    )
    side(
        "sc_use_reversed",
        base_side + "use: {start_s: 50, end_s: 10}\n",
        "rejected",
        "a reversed use window",
    )
    side(
        "sc_colmissing",
        base_side + "columns:\n  voltage: {name: Vbat, unit: V}\n",
        "rejected",
        "a mapped column that is absent",
    )
    side(
        "sc_unit_unknown",
        base_side + "columns:\n  voltage: {name: voltage_V, unit: volts_ish}\n",
        "rejected",
        "an unknown unit",
    )
    side(
        "sc_unit_dim",
        base_side + "columns:\n  voltage: {name: voltage_V, unit: mA}\n",
        "rejected",
        "a unit of the wrong dimension",
    )
    side(
        "sc_nest60",
        base_side + "notes: " + "[" * 60 + "]" * 60 + "\n",
        "rejected",
        "notes nested 60 deep",
    )
    side(
        "sc_alias",
        base_side + "x0: &a [1, 2]\nx1: [*a, *a]\n",
        "rejected",
        "aliases under unknown keys",
    )

    # D. hostile names, good content: accepted and fitted, named as typed
    odd = [
        "with space",
        "ünïcödé",
        "quote'name",
        'dq"name',
        "tab\tname",
        "semi;colon",
        "paren (1)",
        "hash#1",
        "dollar$HOME",
        "star*",
        "back\\slash",
        "-leading-dash",
        "rtl\u202egnp",
        "new\nline",
        "amp&er",
        "pct%20",
    ]
    for stem in odd:
        p = d / f"{stem}.csv"
        p.write_text("\n".join(good) + "\n", encoding="utf-8")
        p.with_suffix(".yaml").write_text(base_side, encoding="utf-8")
        cases.append(Case(f"discharge/{stem}.csv", "accepted", f"name {stem!r}"))
    for stem in ("pack a", "pack_a"):  # 3+ letters: not hashed (section 1), so they collide
        (d / f"{stem}.csv").write_text("\n".join(good) + "\n", encoding="utf-8")
        (d / f"{stem}.yaml").write_text(base_side, encoding="utf-8")
        cases.append(Case(f"discharge/{stem}.csv", "rejected", "two names with one run id"))
    # E. entries that are not logs
    for name, expect, why in (
        ("README.txt", "ignored", "a text file"),
        ("photo.png", "ignored", "a picture"),
        ("UPPER.CSV", "ignored", "an upper-case extension"),
        ("orphan.yaml", "ignored", "a sidecar without a log"),
        (".hidden.csv", "absent", "a hidden file"),
        ("~lock.csv", "absent", "a lock file"),
        ("draft.csv.swp", "absent", "an editor swap file"),
    ):
        (d / name).write_bytes(b"not a log\n")
        cases.append(Case(f"discharge/{name}", expect, why))
    # F. non-regular entries and links
    outside.mkdir(parents=True, exist_ok=True)
    (outside / "elsewhere.csv").write_text("\n".join(good) + "\n", encoding="utf-8")
    (outside / "secret.txt").write_text("api_key: s3cr3t-DO-NOT-LEAK\n", encoding="utf-8")
    (d / "x_dir.csv").mkdir()
    cases.append(Case("discharge/x_dir.csv", "ignored", "a folder named like a log"))
    os.mkfifo(d / "fifo.csv")
    cases.append(Case("discharge/fifo.csv", "ignored", "a FIFO"))
    (d / "dangling.csv").symlink_to(outside / "gone.csv")
    cases.append(Case("discharge/dangling.csv", "ignored", "a dangling link"))
    (d / "loop.csv").symlink_to(d / "loop.csv")
    cases.append(Case("discharge/loop.csv", "ignored", "a link to itself"))
    (d / "devnull.csv").symlink_to("/dev/null")
    cases.append(
        Case(
            "discharge/devnull.csv",
            "rejected",
            "a link to a character device outside raw_data/ (not read)",
        )
    )
    (d / "linked_out.csv").symlink_to(outside / "elsewhere.csv")
    (d / "linked_out.yaml").write_text(base_side, encoding="utf-8")
    cases.append(Case("discharge/linked_out.csv", "rejected", "a link to a CSV outside raw_data/"))
    (d / "passwd.csv").symlink_to("/etc/passwd")
    (d / "passwd.yaml").write_text(base_side, encoding="utf-8")
    cases.append(
        Case("discharge/passwd.csv", "rejected", "a link to a system file (no content quoted)")
    )
    (d / "secret_side.csv").write_text("\n".join(good) + "\n", encoding="utf-8")
    (d / "secret_side.yaml").symlink_to(outside / "secret.txt")
    cases.append(Case("discharge/secret_side.csv", "rejected", "a sidecar linked to a secret file"))
    # G. damaged flight logs
    f = raw / "flight"
    flight_side = (
        "kind: flight\nvehicle: {mass_kg: 0.375, wing: C, battery_capacity_mAh: 850}\n"
        "command: {flap_frequency_Hz: 4.0}\n"
    )

    def flight(name: str, data: bytes, expect: str, defect: str, today: str | None = None) -> None:
        (f / name).write_bytes(data)
        (f / (name.rsplit(".", 1)[0] + ".yaml")).write_text(flight_side, encoding="utf-8")
        cases.append(Case(f"flight/{name}", expect, defect, today))

    tlog = (REALDATA / "flight" / "ardusub-small.tlog").read_bytes()
    dfl = (REALDATA / "flight" / "pymavlink-test.BIN").read_bytes()
    mcap = (REALDATA / "mcap" / "rosbag2-test_bag_for_seek_0.mcap").read_bytes()
    flight("t_empty.tlog", b"", "rejected", "an empty tlog")
    for k in range(3):
        flight(
            f"t_garbage{k}.tlog", rng.bytes(4000 * (k + 1)), "rejected", "random bytes as a tlog"
        )
    for k, cut in enumerate((100, 1000, 20000, len(tlog) // 2)):
        flight(f"t_cut{k}.tlog", tlog[:cut], "any", f"a tlog cut at {cut} bytes")
    flipped = bytearray(tlog[:200000])
    for pos in rng.choice(len(flipped), size=200, replace=False):
        flipped[pos] ^= 0xFF
    flight("t_flipped.tlog", bytes(flipped), "any", "200 flipped bytes")
    shipped = (SHIPPED / "flight" / "rr2_example_f1.tlog").read_bytes()
    flight("t_stub1.tlog", _tlog_head(shipped, 2), "rejected", "a two-packet tlog (87 bytes)")
    flight("t_stub3k.tlog", _tlog_head(shipped, 3000), "flagged", "a 3 kB stub of a good tlog")
    flight("b_empty.bin", b"", "rejected", "an empty DataFlash log")
    flight("b_garbage.bin", rng.bytes(8000), "rejected", "random bytes as a DataFlash log")
    for k, cut in enumerate((4, 89, 3000, len(dfl) // 2)):
        flight(f"b_cut{k}.bin", dfl[:cut], "any", f"a DataFlash log cut at {cut} bytes")
    flight("m_empty.mcap", b"", "rejected", "an empty MCAP")
    flight("m_zeros.mcap", b"\x00" * 4096, "rejected", "zeros as an MCAP")
    flight(
        "m_garbage.mcap", b"\x89MCAP0\r\n" + rng.bytes(3000), "rejected", "the MCAP magic and noise"
    )
    for k, cut in enumerate((8, 30, 800)):
        flight(f"m_cut{k}.mcap", mcap[:cut], "any", f"an MCAP cut at {cut} bytes")
    (f / "nosidecar.tlog").write_bytes(tlog[:30000])
    cases.append(Case("flight/nosidecar.tlog", "any", "a tlog without sidecar"))
    # H. the inputs that once stopped the DAG: deep sidecars are rejected, long names are hashed
    for what, (rel, extra) in DAG_KILLERS.items():
        p = raw / rel
        p.write_text("\n".join(good) + "\n", encoding="utf-8")
        p.with_suffix(".yaml").write_text(base_side + extra, encoding="utf-8")
        cases.append(Case(rel, "rejected" if extra else "accepted", what))
    return cases


def _tlog_head(data: bytes, size: int) -> bytes:
    """The first packets of a tlog cut at a packet boundary: ``size`` bytes at most, or (for a
    ``size`` below 100) that many packets."""
    from fwav_ident.io.mavlink import scan_framing

    starts = scan_framing(data)["offsets"]  # each frame's 8-byte timestamp
    if size < 100:
        return data[: starts[size]]
    return data[: max(s for s in starts if s <= size)]


#: Inputs that stopped the whole workflow at DAG build before the input hardening (a RecursionError
#: in discovery, a PeriodicWildcardError or MissingInputException for the run id): relative path
#: and the text appended to a copy of the base sidecar. They are part of the corpus (section H).
DAG_KILLERS = {
    "sidecar nested 20 000 lists deep": (
        "discharge/deep_list.csv",
        "notes: " + "[" * 20000 + "]" * 20000 + "\n",
    ),
    "sidecar nested 5 000 mappings deep": (
        "discharge/deep_map.csv",
        "notes: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n",
    ),
    "a long non-ASCII name": ("discharge/电池放电试验数据二〇二六年十二月十七日第一回目.csv", ""),
    "240 repeated letters": ("discharge/" + "a" * 240 + ".csv", ""),
    "braces in the name": ("discharge/fz_wildcard_{run_id}.csv", ""),
}
