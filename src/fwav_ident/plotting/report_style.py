"""Shared palette and figure conventions for every figure and table of the validation report.

One colour per wing (A–D) and one per drive-line load, the same in every figure, so a reader who
has learnt "wing C is orange" never has to look at a legend again. The colours are the Okabe–Ito
colour-blind-safe set (Okabe & Ito 2008, "Color Universal Design"); loads not listed here get a
stable colour from a hash of their name (never from the order they happen to be plotted in).

Other figure builders import :func:`wing_colour`, :func:`load_colour` and :data:`MEASURED` /
:data:`MODEL` instead of choosing colours themselves.
"""

from __future__ import annotations

import zlib

#: Okabe–Ito palette (colour-blind safe), in its usual order.
OKABE_ITO: tuple[str, ...] = (
    "#E69F00",  # orange
    "#56B4E9",  # sky blue
    "#009E73",  # bluish green
    "#F0E442",  # yellow
    "#0072B2",  # blue
    "#D55E00",  # vermillion
    "#CC79A7",  # reddish purple
    "#000000",  # black
)

#: One colour per wing of the vehicle trade space ([Roberts2019], wings A–D).
WING_COLOURS: dict[str, str] = {
    "A": "#0072B2",
    "B": "#009E73",
    "C": "#E69F00",
    "D": "#CC79A7",
}

#: Drive-line loads of [ISMA2018] (inertia beams 1-3, wings 1-5, [ISMA2018, sec. 2.1.3]) and their colours.
#: Keys are normalised names (see :func:`load_colour`): ``example-beam1``, ``Beam 1`` and
#: ``beam1`` share one colour.
LOAD_COLOURS: dict[str, str] = {
    "beam1": "#1b9e77",
    "beam2": "#d95f02",
    "beam3": "#7570b3",
    "wing1": "#e7298a",
    "wing2": "#66a61e",
    "wing3": "#e6ab02",
    "wing4": "#a6761d",
    "wing5": "#666666",
}

#: Extra colours for loads not named above (chosen by a stable hash of the name).
_EXTRA: tuple[str, ...] = (
    "#8dd3c7", "#bebada", "#fb8072", "#80b1d3", "#fdb462", "#b3de69", "#fccde5", "#bc80bd",
)

#: Style of measured data and of model predictions (matplotlib keyword arguments).
MEASURED: dict[str, object] = {"color": "#000000", "linestyle": "none", "marker": "o", "markersize": 3}
MODEL: dict[str, object] = {"color": "#D55E00", "linestyle": "-", "linewidth": 1.5}

#: Colours of the report's status badges (HTML/CSS).
STATUS_COLOURS: dict[str, str] = {
    "accepted": "#1a7f37",
    "rejected": "#cf222e",
    "excluded": "#9a6700",
    "ignored": "#6e7781",
    "failed": "#cf222e",
}


def wing_colour(wing: str) -> str:
    """Colour of a wing of the trade space.

    Parameters
    ----------
    wing : str
        Wing letter, ``"A"`` to ``"D"`` (case-insensitive). Other names get a stable colour.

    Returns
    -------
    str
        Hex colour ``"#rrggbb"``.
    """
    key = str(wing).strip().upper()
    return WING_COLOURS.get(key, _hashed(key))


def load_colour(load: str) -> str:
    """Colour of a drive-line load (``load.name`` of the sweep sidecars).

    Names are matched case-insensitively with separators and a leading ``example`` (the synthetic
    lab's prefix) removed: ``"example-beam1"``, ``"Beam 1"`` and ``"beam1"`` are one load. Unknown
    names get a colour from a stable hash (CRC-32) of the name, so a load keeps its colour from
    run to run and from figure to figure.
    """
    key = "".join(ch for ch in str(load).lower() if ch.isalnum())
    key = key.removeprefix("example") or key
    return LOAD_COLOURS.get(key, _hashed(key))


def _hashed(key: str) -> str:
    return _EXTRA[zlib.crc32(key.encode("utf-8")) % len(_EXTRA)]


def apply_style() -> None:
    """Set the matplotlib defaults the report's figures share (grid, font sizes, no top/right spines).

    Call it in a figure script, not at import time (no hidden global state on import).
    """
    import matplotlib as mpl

    mpl.rcParams.update(
        {
            "figure.dpi": 100,
            "savefig.dpi": 120,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "font.size": 9,
            "legend.fontsize": 8,
            "legend.frameon": False,
        }
    )
