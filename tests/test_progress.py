"""The one-line progress helper: counts, throttling, remaining-time estimate, where it writes."""

from __future__ import annotations

import io

import pytest

from fwav_ident.progress import Progress, format_duration, progress


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_lines_count_extrapolate_and_are_throttled():
    clock, out = Clock(), io.StringIO()
    bar = Progress(4, "fit battery g", unit="forms", min_interval_s=10, stream=out, clock=clock)
    clock.t += 5
    bar.update()          # 5 s after the start line: throttled
    clock.t += 15
    bar.update()          # 2 done in 20 s -> 20 s remaining
    clock.t += 1
    bar.update()          # throttled
    clock.t += 1
    bar.update()          # the last is always printed
    lines = out.getvalue().splitlines()
    assert lines == ["fit battery g: 0/4 forms done, elapsed 0 s",
                     "fit battery g: 2/4 forms done, elapsed 20 s, remaining ~20 s",
                     "fit battery g: 4/4 forms done, elapsed 22 s"]
    assert bar.lines == lines


def test_iterator_form_and_an_early_stop_is_reported():
    out = io.StringIO()
    assert list(progress(range(3), "cases", stream=out, min_interval_s=0)) == [0, 1, 2]
    assert out.getvalue().splitlines()[-1].startswith("cases: 3/3 items done")
    out = io.StringIO()
    with pytest.raises(RuntimeError):
        with Progress(5, "profile GJ", stream=out) as bar:
            bar.update()
            raise RuntimeError("solver failed")
    assert out.getvalue().splitlines()[-1].endswith("(stopped: RuntimeError)")


def test_writes_to_the_stderr_of_the_moment(capsys):
    bar = Progress(1, "x")
    bar.update()
    err = capsys.readouterr().err.splitlines()
    assert err == ["x: 0/1 items done, elapsed 0 s", "x: 1/1 items done, elapsed 0 s"]


@pytest.mark.parametrize("s, text", [(0.4, "0 s"), (59.6, "1 min 00 s"), (185, "3 min 05 s"),
                                     (3720, "1 h 02 min")])
def test_format_duration(s, text):
    assert format_duration(s) == text


def test_negative_total_is_an_error():
    with pytest.raises(ValueError, match="total = -1"):
        Progress(-1, "bad")
