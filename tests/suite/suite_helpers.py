"""Helpers the suite tests import by a name no other test folder uses (pytest prepend mode)."""

from pathlib import Path

from cliserver import hilqual

__all__ = ["DATA", "hilqual"]

#: the small test catalogues and figure files of the suite tests
DATA = Path(__file__).parent / "data"
