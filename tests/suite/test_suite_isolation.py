"""One experiment's failure -- at calibration or while it runs -- is that experiment's error
verdict with the exception's type and message; the rest of the suite runs."""

import json

import pytest

from suite_helpers import DATA
from hilqual.paths import RIGS_DIR
from hilqual.results import load_results

OK = DATA / "ok"


@pytest.fixture
def catalogue(tmp_path):
    """The test catalogue's two good experiments, one on a rig whose calibration divides by
    zero (near-zero inertias) and one whose run takes a math domain error (a supply flow
    the Moog valve cannot give)."""
    folder = tmp_path / "catalogue"
    (folder / "rigs").mkdir(parents=True)
    rig = (RIGS_DIR / "gatech-2005.toml").read_text()
    for old in ('rotor_inertia = { value = "9.9e-3 kg*m^2"',
                'coupling_inertia = { value = "0.0181 lbf*in*s^2"',
                'inertia = { value = "35e-6 kg*m^2"'):
        assert old in rig, old
        rig = rig.replace(old, old.split("=")[0] + '= { value = "1e-15 kg*m^2"', 1)
    (folder / "rigs" / "near-zero-inertia.toml").write_text(rig)
    for path in OK.glob("*.toml"):
        (folder / path.name).write_text(path.read_text())
    s3 = (OK / "S3-speed-step-short.toml").read_text()
    (folder / "S3-near-zero-inertia.toml").write_text(
        s3.replace('id = "S3-speed-step-short"', 'id = "S3-near-zero-inertia"')
          .replace('duration = "3 s"', 'duration = "3 s"\nrig = "rigs/near-zero-inertia.toml"'))
    (folder / "S3-supply-flow-too-high.toml").write_text(
        s3.replace('id = "S3-speed-step-short"', 'id = "S3-supply-flow-too-high"')
          .replace('supply = "off"', 'supply = "regulated"\nsupply_flow = "20 gpm"'))
    return folder


def test_failing_experiments_err_and_the_others_run(run_cli, tmp_path, catalogue):
    result = run_cli("run-suite", "--catalogue", catalogue, "--seeds", "1", "--no-report",
                     "--jobs", "2", "--out", tmp_path / "run")
    assert result.returncode == 1, result.stdout + result.stderr  # the two errors count
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    status = {e["id"]: e for e in document["experiments"]}
    for healthy in ("S3-speed-step-short", "K3-speed-chirp-short"):  # ran and were judged
        assert status[healthy]["error"] is None and status[healthy]["status"] != "error"
        assert status[healthy]["health"]["verdict"] == "pass"
    calibration = status["S3-near-zero-inertia"]
    assert calibration["status"] == "error"
    # the compiled engine divides with numpy's error model: a shaft without inertia diverges
    assert ("preparing near-zero-inertia.toml failed: SimulationError: the simulation diverged"
            in calibration["error"])
    running = status["S3-supply-flow-too-high"]
    assert running["status"] == "error"
    assert "ValueError: math domain error" in running["error"]
    for entry in (calibration, running):  # every verdict of it errs, with the reason
        assert {c["verdict"] for c in entry["criteria"]} == {"error"}
        assert entry["health"]["outcome"] == "error" and entry["error"] in entry["health"]["reason"]
    counted = {(r.experiment, r.figure) for r in load_results(tmp_path / "run").counted}
    assert counted == {("S3-near-zero-inertia", "H1"), ("S3-supply-flow-too-high", "H1")}
    assert "the simulation diverged" in result.stdout and "math domain error" in result.stdout
