"""Inputs the hardening tests edit into bad ones (imported by a name no other test folder
uses: pytest's prepend mode): the short S3 experiment, the thesis rig file and a sweep."""

import textwrap
from pathlib import Path

from hilqual.paths import RIGS_DIR

OK = Path(__file__).resolve().parents[1] / "suite" / "data" / "ok"
S3 = (OK / "S3-speed-step-short.toml").read_text()
RIG = (RIGS_DIR / "gatech-2005.toml").read_text()
SWEEP = textwrap.dedent('''
    experiment = "S3-speed-step"
    samples = 4
    [parameters]
    "rig.hose.bulk_modulus" = { dist = "uniform", low = 0.4e9, high = 1.4e9, unit = "Pa" }
    [[criteria]]
    metric = "settling_time_s"
    band = { at_most = 0.05 }
''')
