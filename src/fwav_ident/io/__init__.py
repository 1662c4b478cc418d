"""Readers for every log format of docs/data-contract.md, and the writers the synthetic lab needs.

This is the only package that touches pymavlink or mcap, and it imports them lazily.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the workflow imports fwav_ident.io.sidecar at parse time; pandas costs ~3 s
    import pandas as pd

from fwav_ident.exceptions import Problem


@dataclass
class ReadResult:
    """What a reader returns: the canonical table, non-fatal problems and facts for the QC record."""

    table: pd.DataFrame
    problems: list[Problem] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
