"""Paths the servo-valve tests share: the rig file, the catalogue's files, test data."""

from pathlib import Path

from hilqual.paths import DEFAULT_CATALOGUE, RIGS_DIR

RIG_FILE = RIGS_DIR / "servo-valve-ramden.toml"
DATA = Path(__file__).parent / "data"


def catalogue_file(prefix: str) -> Path:
    """The catalogue's experiment file whose id starts with ``prefix``."""
    (path,) = sorted(DEFAULT_CATALOGUE.glob(f"{prefix}-*.toml"))
    return path
