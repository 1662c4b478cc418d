"""fwav-ident: flapping-wing vehicle lab logs to fitted physical models and a validated system simulation."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fwav-ident")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"
