"""Sphinx configuration of the fwav-ident documentation site (``make docs``, offline)."""

from __future__ import annotations

import os
from importlib.metadata import version as _version

os.environ.setdefault("MPLBACKEND", "Agg")

project = "fwav-ident"
author = "the fwav-ident developers"
copyright = "the fwav-ident developers, BSD-3-Clause"
release = _version("fwav-ident")
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]

# The API reference is generated from the docstrings at every build (never edited by hand).
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence"]

html_theme = "alabaster"
html_title = "fwav-ident"
html_static_path = []
# Offline: no external fonts, no analytics, nothing fetched at view time.
html_theme_options = {"font_family": "sans-serif", "head_font_family": "sans-serif",
                      "code_font_family": "monospace", "page_width": "1100px"}
# No MathJax (it would load from a CDN): the pages carry their equations as plain text.

# A module's References section lists its sources whether or not the text cites each by number.
suppress_warnings = ["ref.citation"]


def _skip_type_aliases(app, what, name, obj, skip, options):
    """Leave module-level type aliases (``Record = tuple[...]``) out of the API pages."""
    import types
    import typing

    if isinstance(obj, (types.GenericAlias, typing._GenericAlias)):  # noqa: SLF001
        return True
    return None


def _share_numpydoc_template_bytecode():
    """Compile numpydoc's docstring template once per build instead of once per docstring.

    numpydoc (1.11) builds a new Jinja environment for every docstring it renders and compiles
    its template again each time: 4200 compilations, about a quarter of this site's build CPU.
    An in-memory Jinja bytecode cache shared by those environments skips the compilation. Jinja
    still reads the template's source every time and compiles it again when its checksum
    changes, so the pages are the same. A no-op where numpydoc is laid out otherwise.
    """
    try:
        from jinja2 import BytecodeCache
        from numpydoc import docscrape_sphinx
    except ImportError:  # pragma: no cover - the docs extra is not installed
        return
    base = getattr(docscrape_sphinx, "SandboxedEnvironment", None)
    if base is None or getattr(base, "_fwav_shared_bytecode", False):
        return

    class _MemoryBytecode(BytecodeCache):
        def __init__(self):
            self.store: dict[str, bytes] = {}

        def load_bytecode(self, bucket):
            code = self.store.get(bucket.key)
            if code is not None:
                bucket.bytecode_from_string(code)   # reset by Jinja if the checksum differs

        def dump_bytecode(self, bucket):
            self.store[bucket.key] = bucket.bytecode_to_string()

    shared = _MemoryBytecode()

    class _Environment(base):
        _fwav_shared_bytecode = True

        def __init__(self, *args, **kwargs):
            kwargs.setdefault("bytecode_cache", shared)
            super().__init__(*args, **kwargs)

    docscrape_sphinx.SandboxedEnvironment = _Environment


def setup(app):
    _share_numpydoc_template_bytecode()
    app.connect("autodoc-skip-member", _skip_type_aliases)
