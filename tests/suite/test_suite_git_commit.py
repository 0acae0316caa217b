"""results.json names the code that ran: the git commit of the checkout (provenance)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

from hilqual.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_results_record_the_commit_of_the_checkout(tmp_path):
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=12", "HEAD"],
                          capture_output=True, text=True, check=False)
    if head.returncode != 0:
        pytest.skip("not a git checkout: results.json records git_commit null")
    code = main(["run", "R1-rig-facts", "--seeds", "1", "--no-report", "--out", str(tmp_path / "run"),
                 "--history", str(tmp_path / "h.sqlite")])
    assert code in (0, 1)
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    assert re.fullmatch(r"[0-9a-f]{12}(\+dirty)?", document["git_commit"])
    assert document["git_commit"].split("+")[0] == head.stdout.strip()
