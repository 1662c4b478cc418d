"""The synthetic lab: every bench experiment and flight simulated from known parameters.

:func:`write_examples` fills a ``raw_data``-shaped folder with the example logs the repository
ships. Each kind's generator lives in its own module and records the true parameters in the
sidecar's ``synthetic`` block; the real Enertech discharge curves are converted beside them.
"""

from __future__ import annotations

import importlib
from pathlib import Path

#: kind folder -> (module, function) of its generator: ``function(out_dir, seed) -> list[Path]``.
GENERATORS: dict[str, tuple[str, str]] = {
    "dynamometer": ("fwav_ident.synth.dynamometer", "write_dynamometer_examples"),
    "geartrain_sweep": ("fwav_ident.synth.geartrain", "write_geartrain_examples"),
    "driveline_sweep": ("fwav_ident.synth.driveline", "write_driveline_examples"),
    "discharge": ("fwav_ident.synth.discharge", "write_discharge_examples"),
    "flight": ("fwav_ident.synth.flight", "write_flight_examples"),
    "wing_bench": ("fwav_ident.synth.wing_bench", "write_wing_bench_examples"),
}


def write_examples(out_dir: str | Path, seed: int = 2026, kinds: list[str] | None = None,
                   realdata_dir: str | Path | None = None) -> dict[str, list[Path]]:
    """Generate the example logs of every kind (or of ``kinds``) under ``out_dir/<kind>/``.

    ``realdata_dir`` (the folder holding ``battery/enertech-*``) adds the converted real discharge
    curves to ``out_dir/discharge``. Seeds differ per kind but derive from ``seed``.
    """
    out_dir = Path(out_dir)
    written: dict[str, list[Path]] = {}
    for i, (kind, (module, func)) in enumerate(GENERATORS.items()):
        if kinds is not None and kind not in kinds:
            continue
        target = out_dir / kind
        target.mkdir(parents=True, exist_ok=True)
        generator = getattr(importlib.import_module(module), func)
        written[kind] = list(generator(target, seed + 101 * i))
    if realdata_dir is not None and (kinds is None or "discharge" in kinds):
        from fwav_ident.synth.enertech import convert_enertech

        written.setdefault("discharge", []).extend(
            convert_enertech(Path(realdata_dir) / "battery", out_dir / "discharge"))
    return written
