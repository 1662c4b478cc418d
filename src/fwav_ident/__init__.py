"""fwav-ident: flapping-wing vehicle lab logs to fitted physical models and a validated system simulation."""

from __future__ import annotations


def __getattr__(name: str) -> str:
    """``fwav_ident.__version__``, looked up on first use: ``importlib.metadata`` is not imported
    at start-up by the workflow jobs that never ask for it (the ingest jobs)."""
    if name != "__version__":
        raise AttributeError(f"module 'fwav_ident' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("fwav-ident")
    except PackageNotFoundError:  # running from a source tree without installation
        value = "0.0.0+unknown"
    globals()["__version__"] = value
    return value
