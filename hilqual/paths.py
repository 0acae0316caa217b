"""Where hilqual's bundled data live (the repository's reference_data/ and experiments/).

Plain paths, no imports beyond pathlib: the command line builds its defaults from them without
loading anything heavy.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["REFERENCE_DATA", "FIGURES_FILE", "DEFAULT_CATALOGUE", "RIGS_DIR", "APPROVED_DIR"]

#: ``reference_data/`` of the repository (next to the ``hilqual`` package)
REFERENCE_DATA = Path(__file__).resolve().parents[1] / "reference_data"
#: the thesis's figures and the gate's requirements
FIGURES_FILE = REFERENCE_DATA / "thesis" / "figures.toml"
#: the bundled catalogue
DEFAULT_CATALOGUE = REFERENCE_DATA.parent / "experiments"
#: rig files by name: ``rig = "gatech-2005"`` -> ``reference_data/rigs/gatech-2005.toml``
RIGS_DIR = REFERENCE_DATA / "rigs"
#: the approved verdicts the project's CI checks (``hilqual approve``)
APPROVED_DIR = REFERENCE_DATA / "approved"
