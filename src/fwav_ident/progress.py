"""One-line progress for long loops a person watches (fits, profiles, trade-space cases).

Each update that is printed is one line, for example::

    fit battery enertech: 2/4 forms done, elapsed 31 s, remaining ~31 s

written to standard error at the moment of printing, so inside a workflow job
(:func:`fwav_ident.pipeline.joblog.job_log`) it lands in the job's log and on a terminal it shows
as it comes. A line is printed at the start (``0/N``) and after the last item, and in between at
most once per ``min_interval_s``. The remaining time is extrapolated from the mean time per item so
far. No dependency (tqdm was dropped on purpose: its carriage-return bars make unreadable logs).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TextIO, TypeVar

__all__ = ["Progress", "progress", "format_duration"]

T = TypeVar("T")


def format_duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"`` or ``"1 h 02 min"`` (rounded to whole seconds)."""
    s = int(round(max(float(seconds), 0.0)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """Count ``done`` out of ``total`` items and print a throttled one-line status.

    Parameters
    ----------
    total : int
        Number of items. [-]
    label : str
        What is being done (``"fit battery enertech"``); starts every line.
    unit : str, optional
        Plural noun of the items (``"forms"``, ``"cases"``).
    min_interval_s : float, optional
        Least time between two printed lines, the start and the last excepted. [s]
    stream : file-like, optional
        Where to write; default: ``sys.stderr`` as it is when a line is printed.
    clock : callable, optional
        Monotonic clock in seconds (tests pass a fake one).
    """

    def __init__(self, total: int, label: str, *, unit: str = "items",
                 min_interval_s: float = 10.0, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if total < 0:
            raise ValueError(f"progress {label!r}: total = {total}, expected >= 0")
        self.total, self.label, self.unit = int(total), label, unit
        self.min_interval_s = float(min_interval_s)
        self._stream, self._clock = stream, clock
        self.done = 0
        self.t0 = clock()
        self.lines: list[str] = []
        self._emit(self.line())
        self._last_print = self.t0

    def line(self) -> str:
        """The status line for the current count."""
        elapsed = self._clock() - self.t0
        text = (f"{self.label}: {self.done}/{self.total} {self.unit} done, "
                f"elapsed {format_duration(elapsed)}")
        if 0 < self.done < self.total:
            remaining = elapsed / self.done * (self.total - self.done)
            text += f", remaining ~{format_duration(remaining)}"
        return text

    def update(self, n: int = 1, *, note: str | None = None) -> None:
        """Count ``n`` more items done; print if it is the last or the interval has passed."""
        self.done = min(self.done + int(n), self.total)
        now = self._clock()
        if self.done >= self.total or now - self._last_print >= self.min_interval_s:
            self._emit(self.line() + (f" ({note})" if note else ""))
            self._last_print = now

    def _emit(self, text: str) -> None:
        self.lines.append(text)
        stream = self._stream if self._stream is not None else sys.stderr
        print(text, file=stream, flush=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if exc[0] is not None and self.done < self.total:
            why = "the loop ended early" if exc[0] is GeneratorExit else exc[0].__name__
            self._emit(self.line() + f" (stopped: {why})")


def progress(items: Iterable[T], label: str, *, total: int | None = None, unit: str = "items",
             min_interval_s: float = 10.0, stream: TextIO | None = None) -> Iterator[T]:
    """Yield from ``items`` and report each one done (see :class:`Progress`).

    ``total`` defaults to ``len(items)``. An item counts as done when the loop asks for the next
    one, so the line printed after the last item says ``total/total``.
    """
    if total is None:
        total = len(items)  # type: ignore[arg-type]
    bar = Progress(total, label, unit=unit, min_interval_s=min_interval_s, stream=stream)
    with bar:
        for item in items:
            yield item
            bar.update()
