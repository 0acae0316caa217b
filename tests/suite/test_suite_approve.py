"""``hilqual approve``: the approved verdicts the project's CI holds every run to.

.ci/run runs the suite (whose own gate may fail honestly) and then
``hilqual approve RUN_DIR --check`` against reference_data/approved/: these tests run that
check as CI does, on the small test catalogue, and flip one approved verdict by hand.
"""

import json
from pathlib import Path

import pytest

from suite_helpers import DATA, hilqual

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def approved_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("approve")
    ran = hilqual("run-suite", "--catalogue", DATA / "ok", "--out", tmp / "run", "--no-report",
                  cwd=tmp)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    approved = hilqual("approve", tmp / "run", "--approved", tmp / "approved", cwd=tmp)
    assert approved.returncode == 0, approved.stdout + approved.stderr
    return tmp


def test_approving_writes_one_line_per_verdict_and_marks_the_run(approved_run):
    path = approved_run / "approved" / "gatech-2005.json"
    document = json.loads(path.read_text())
    assert document["seeds"] == [0, 1, 2]
    assert document["verdicts"]["K3-speed-chirp-short :: K3 bandwidth_90deg_hz #0"] == "pass pass pass"
    assert "S3-speed-step-short :: H1 whole_record_health" in document["verdicts"]
    lines = path.read_text().splitlines()
    assert any(line.strip().startswith('"K3-speed-chirp-short :: K3 bandwidth_90deg_hz #0"')
               for line in lines)  # a verdict per line: an approval's diff is readable


def test_the_same_run_matches(run_cli, approved_run):
    check = run_cli("approve", approved_run / "run", "--check", "--approved",
                    approved_run / "approved")
    assert check.returncode == 0, check.stdout + check.stderr
    assert "MATCH" in check.stdout


def test_a_verdict_flipped_by_hand_fails_the_check(run_cli, approved_run, tmp_path):
    folder = tmp_path / "flipped"
    folder.mkdir()
    document = json.loads((approved_run / "approved" / "gatech-2005.json").read_text())
    key = "S3-speed-step-short :: S4 delay_s #0"
    assert document["verdicts"][key] == "pass pass pass"  # Fig. 37's 9 ms, at every seed
    document["verdicts"][key] = "fail pass pass"
    (folder / "gatech-2005.json").write_text(json.dumps(document))
    check = run_cli("approve", approved_run / "run", "--check", "--approved", folder)
    assert check.returncode == 1, check.stdout + check.stderr
    assert f"verdict changed: {key}: approved fail pass pass, now pass pass pass" in check.stdout


def test_an_unexpected_pass_is_a_difference_too(run_cli, approved_run, tmp_path):
    """An approved failure that now passes must be approved as well (either direction)."""
    folder = tmp_path / "was_failing"
    folder.mkdir()
    document = json.loads((approved_run / "approved" / "gatech-2005.json").read_text())
    document["verdicts"]["K3-speed-chirp-short :: H1 whole_record_health"] = "fail fail fail"
    (folder / "gatech-2005.json").write_text(json.dumps(document))
    check = run_cli("approve", approved_run / "run", "--check", "--approved", folder)
    assert check.returncode == 1 and "H1 whole_record_health" in check.stdout


def test_a_regressed_metric_fails_the_check(run_cli, approved_run, tmp_path):
    worse = run_cli("run-suite", "--catalogue", DATA / "ok", "--out", tmp_path / "worse",
                    "--no-report", "--baseline", "none", "--set", "amplifier.torque_limit=9.75 N*m")
    assert worse.returncode in (0, 1)
    # the approved file is for the unmodified rig file: same file hash, so it applies
    check = run_cli("approve", tmp_path / "worse", "--check", "--approved",
                    approved_run / "approved")
    assert check.returncode == 1
    assert "regressed against the approved run" in check.stdout


def test_a_partial_run_cannot_be_approved(run_cli, tmp_path):
    run_cli("run-suite", "--catalogue", DATA / "ok", "-k", "S3", "--out", tmp_path / "part",
            "--no-report")
    refused = run_cli("approve", tmp_path / "part", "--approved", tmp_path / "approved")
    assert refused.returncode == 2 and "partial run" in refused.stderr
    assert not (tmp_path / "approved").exists()


def test_ci_runs_the_suite_against_the_approved_verdicts():
    """.ci/run lets the suite's gate fail (exit 1) but not an input error, then checks the
    approved verdicts; the bundled catalogue has an approved file."""
    script = (REPO / ".ci" / "run").read_text()
    assert 'hilqual approve "$gate_dir" --check' in script
    assert '[ "$gate" -gt 1 ]' in script
    assert (REPO / "reference_data" / "approved" / "gatech-2005.json").is_file()
