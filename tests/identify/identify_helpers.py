"""Helpers of the identification tests (a module of its own name: another folder's conftest may be
the one imported as ``conftest`` in a full run)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import tomlkit

from hilqual.qualify.figures import FIGURES_FILE, REFERENCE_DATA

#: the bundled catalogue (the tests use its S3 speed step and its pressure experiments)
CATALOGUE = REFERENCE_DATA.parent / "experiments"


def small_figures(path: Path, s3_band: dict) -> Path:
    """The thesis's S3, S4 and R5 rows with S3's band replaced: a figures file the S3 experiment
    loads against (its criteria name those three figures)."""
    document = tomlkit.parse(FIGURES_FILE.read_text(encoding="utf-8"))
    rows = tomlkit.aot()
    for row in document["row"]:
        if row["id"] in ("S3", "S4", "R5"):
            if row["id"] == "S3":
                band = tomlkit.inline_table()
                band.update(s3_band)
                row["check"][0]["band"] = band
            rows.append(row)
    out = tomlkit.document()
    out["schema"] = 1
    out["row"] = rows
    path.write_text(tomlkit.dumps(out), encoding="utf-8")
    return path


def spec_text(figures: Path, budget: int = 12, extra: str = "") -> str:
    """A two-parameter identification on the S3 speed step (one generation = 6 evaluations)."""
    return textwrap.dedent(f'''
        title = "S3 test identification"
        figures = "{figures}"
        catalogue = "{CATALOGUE}"
        training = ["S3"]
        held_out = ["S4"]
        seeds = [0]
        held_out_seeds = [0]
        budget = {budget}
        seed = 1
        {extra}
        [parameters]
        "rig.amplifier.torque_time_constant" = {{}}
        "rig.gear_motor.viscous_friction" = {{}}
    ''')
