"""Atomic writers for every file the pipeline produces.

Each writer takes ``(path, payload)`` in that order, creates the parent directory, writes to a
temporary file beside the target (same directory, so the rename never crosses a file system) and
renames it into place with :func:`os.replace`: a reader (or a killed job) sees the old file or the
new one, never half of one. Temporary files are removed on any error, and the file mode follows
the umask (``tempfile.mkstemp`` alone would leave 0600).

Conventions: JSON with ``indent=2``, non-finite floats written as ``null`` (never ``NaN``), a
trailing newline; CSV without the index and with ``\\n`` line ends; parquet without the index;
figures in the format of the path's suffix.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

__all__ = ["write_bytes", "write_text", "write_json", "write_csv", "write_parquet", "write_npz",
           "save_figure", "open_binary", "json_text", "FILE_MODE"]


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: Mode of the files the pipeline writes (what ``open`` would give under the current umask).
FILE_MODE = _umask_mode()


def _replace_with(path: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` on a temporary name beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=f".tmp{path.suffix}")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextlib.contextmanager
def open_binary(path: str | os.PathLike) -> Iterator[io.BufferedWriter]:
    """A binary file handle for a writer that streams (a log writer, a container format).

    The handle writes to a temporary file beside ``path``, renamed into place when the ``with``
    block ends without an error; on an error the temporary is removed and the old file kept.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=f".tmp{path.suffix}")
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    return _replace_with(path, lambda tmp: Path(tmp).write_bytes(data))


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8, line ends as given) to ``path`` atomically; returns the path."""
    def _w(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
    return _replace_with(path, _w)


def json_text(obj: Any, *, indent: int | None = 2, sort_keys: bool = False,
              default: Callable[[Any], Any] | None = None) -> str:
    """The JSON text the writers produce (numpy types converted, non-finite floats as null).

    ``default`` is passed to :func:`json.dumps` (e.g. ``str`` for dates); without it an object
    JSON cannot represent raises ``TypeError``.
    """
    from fwav_ident.fitting.paramfile import json_safe

    return json.dumps(json_safe(obj), indent=indent, allow_nan=False, sort_keys=sort_keys,
                      default=default) + "\n"


def write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2,
               sort_keys: bool = False, default: Callable[[Any], Any] | None = None) -> Path:
    """Write ``obj`` as JSON (see :func:`json_text`) atomically; returns the path."""
    return write_text(path, json_text(obj, indent=indent, sort_keys=sort_keys, default=default))


def write_csv(path: str | os.PathLike, df, *, float_format: str | None = None) -> Path:
    """Write a DataFrame as CSV (no index, ``\\n`` line ends) atomically; returns the path."""
    return write_text(path, df.to_csv(index=False, lineterminator="\n", float_format=float_format))


def write_parquet(path: str | os.PathLike, df) -> Path:
    """Write a DataFrame as parquet (no index) atomically; returns the path."""
    return _replace_with(path, lambda tmp: df.to_parquet(tmp, index=False))


def write_npz(path: str | os.PathLike, arrays) -> Path:
    """Write named numpy arrays as an uncompressed ``.npz`` atomically; returns the path."""
    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return write_bytes(path, buf.getvalue())


def save_figure(path: str | os.PathLike, fig, *, dpi: int = 110, close: bool = True,
                **savefig_kwargs) -> Path:
    """Save a matplotlib figure atomically, in the format of the path's suffix (default png).

    ``bbox_inches="tight"`` unless given. With ``close`` (default) a pyplot figure is closed
    afterwards so long loops do not accumulate open figures.
    """
    savefig_kwargs.setdefault("bbox_inches", "tight")
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, **savefig_kwargs)
    out = write_bytes(path, buf.getvalue())
    if close:
        import sys

        plt = sys.modules.get("matplotlib.pyplot")
        if plt is not None:
            plt.close(fig)
    return out
