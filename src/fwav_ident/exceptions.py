"""Error types and the QC problem record (docs/data-contract.md section 5, "QC record").

Readers never print: they return a list of :class:`Problem` for defects they can live with and
raise :class:`LogRejected` (carrying every problem found so far) for defects they cannot.
Severity decides a log's status: any ``error`` rejects it; ``warning`` keeps it.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

Severity = Literal["error", "warning", "info"]

#: Characters shown escaped wherever a name or a text from a file reaches a message: C0 and C1
#: controls (tab, newline, ...), and the bidirectional controls that reorder what a reader sees
#: (U+061C, U+200E, U+200F, U+202A-U+202E, U+2066-U+2069).
_UNPRINTABLE = re.compile(r"[\x00-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
_SHORT_ESCAPES = {"\t": "\\t", "\n": "\\n", "\r": "\\r"}


def _escape_char(m: re.Match) -> str:
    c = m.group(0)
    if c in _SHORT_ESCAPES:
        return _SHORT_ESCAPES[c]
    return f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}"


def printable(text: object) -> str:
    """``text`` with control and bidirectional-control characters escaped (``\\t``, ``\\n``,
    ``\\u202e``), so a file name is shown as typed, on one line, in reading order."""
    return _UNPRINTABLE.sub(_escape_char, str(text))


@dataclass(frozen=True)
class Problem:
    """One defect found in a log or its sidecar.

    Parameters
    ----------
    severity : {"error", "warning", "info"}
        ``error`` rejects the log, ``warning`` keeps it.
    code : str
        Stable machine-readable code, e.g. ``nan_run``, ``missing_column``, ``unknown_unit``.
    message : str
        One line for a technician: what was found and what was expected. No tabs or newlines.
    where : dict
        Location, any of ``file``, ``line``, ``column``, ``time_s``, ``key``, ``offset``.
    """

    severity: Severity
    code: str
    message: str
    where: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["message"] = printable(" ".join(str(d["message"]).split()))
        return d


class FwavError(Exception):
    """Base class of the package's errors."""


class DataFormatError(FwavError, ValueError):
    """A log or sidecar does not have the expected format."""


class SidecarError(DataFormatError):
    """A sidecar (or the merged defaults) is missing, unparsable or fails its schema."""


class ConfigError(FwavError, ValueError):
    """``config/config.yaml`` is invalid."""


class FitError(FwavError, RuntimeError):
    """A fit could not be set up (no usable data); non-convergence is *not* an exception."""


class LogRejected(DataFormatError):
    """Raised by a reader for a defect that rejects the log.

    ``problems`` holds every problem found before (and including) the fatal one.
    """

    def __init__(self, problems: list[Problem] | Problem):
        self.problems = [problems] if isinstance(problems, Problem) else list(problems)
        errors = [p for p in self.problems if p.severity == "error"] or self.problems
        super().__init__("; ".join(p.message for p in errors))


def reject(code: str, message: str, *, previous: list[Problem] | None = None, **where: Any) -> LogRejected:
    """Build a :class:`LogRejected` for one error, keeping earlier problems (``raise reject(...)``)."""
    return LogRejected([*(previous or []), Problem("error", code, message, where)])
