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


def setup(app):
    app.connect("autodoc-skip-member", _skip_type_aliases)
