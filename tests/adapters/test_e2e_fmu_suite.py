"""End to end: ``hilqual run-suite --rig model.fmu -k ...`` on S1, S3
and P4 of an FMU built with pythonfmu (FMI 2.0) and pythonfmu3 (FMI 3.0): results.json holds
the analytic -90 deg bandwidths, settling time and delay, and the verdicts they give."""

import json

import numpy as np
import pytest

from cli_runs import copy_catalogue, hilqual_cli, sha256
from fmu_models import PRESSURE, SPEED, analytic_bandwidth_hz, analytic_settling_time_s
from hilqual.catalogue.loader import load_experiment
from hilqual.qualify.figures import load_figures
from hilqual.rig import load_rig
from hilqual.results import results_from_document
from known_metrics import DT, KNOWN_IDS, known_metrics, known_verdicts

#: the -k pattern of the run: S1, S3 and P4 (a glob), not Z1
PATTERN = "[SP]?-*"


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory, experiments_dir):
    """S1, S3, P4 and Z1, which ``-k`` leaves out."""
    return copy_catalogue(experiments_dir, tmp_path_factory.mktemp("fmu_catalogue"),
                          KNOWN_IDS + ("Z1-pressure-chirp-zero-flow",))


# one process per FMI version: pythonfmu's and pythonfmu3's runtimes crash in one process
# (fmu_subprocess.py); run-suite runs each in its own
@pytest.fixture(scope="module", params=["fmu2", "fmu3"])
def run(request, catalogue, tmp_path_factory):
    fmu = request.getfixturevalue(request.param)
    folder = tmp_path_factory.mktemp(f"run_{request.param}")
    done = hilqual_cli("run-suite", "--rig", fmu, "--catalogue", catalogue, "-k", PATTERN,
                       "--seeds", "1", "--no-report", "--baseline", "none", "--out",
                       folder / "run", cwd=folder)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    document = json.loads((folder / "run" / "results.json").read_text(encoding="utf-8"))
    return fmu, document, {e["id"]: e for e in document["experiments"]}


def _value(experiments, experiment_id, metric):
    return experiments[experiment_id]["metrics"][metric]["per_seed"][0]


def test_the_fmu_is_the_rig_and_k_selects(run):
    fmu, document, experiments = run
    assert document["rig"]["adapter"] == "fmu"
    assert document["rig"]["file_sha256"] == sha256(fmu)
    assert document["catalogue"]["experiments"] == list(KNOWN_IDS)  # not Z1
    assert document["catalogue"]["partial"] and document["catalogue"]["selection"] == PATTERN
    assert document["seeds"] == [0]
    assert document["gate"]["verdict"] == "pass" and results_from_document(document).counted == []


def test_bandwidths_are_the_analytic_ones(run):
    _, _, experiments = run
    # within 3 % of the -90 deg frequency of c2d(G, zoh) * z^-d, the response
    # the harness sees at its 1 kHz samples
    np.testing.assert_allclose(_value(experiments, "S1-speed-chirp", "bandwidth_90deg_hz"),
                               analytic_bandwidth_hz(SPEED, DT), rtol=0.03)
    np.testing.assert_allclose(_value(experiments, "P4-pressure-chirp-flow", "bandwidth_90deg_hz"),
                               analytic_bandwidth_hz(PRESSURE, DT), rtol=0.03)


def test_settling_and_delay_are_the_analytic_ones(run):
    _, _, experiments = run
    # settling (the experiment's 5 % band) within one sample: the step is read at 1 kHz
    np.testing.assert_allclose(_value(experiments, "S3-speed-step", "settling_time_s"),
                               analytic_settling_time_s(SPEED, 0.05), atol=DT)
    # the delay within one sample of the model's pure delay; exactly one step more
    # (the input set at t reaches the output read at t + dt), to half a sample
    delay = _value(experiments, "S3-speed-step", "delay_s")
    assert abs(delay - SPEED.delay_s) <= DT + 1e-9
    np.testing.assert_allclose(delay, SPEED.delay_s + DT, atol=0.5 * DT)


def test_verdicts_are_those_of_the_known_metrics(run, catalogue):
    """Every criterion's verdict is the one its band gives the analytic value, and every
    run is healthy (a stable linear model, torque below its limit, no NaN)."""
    _, _, experiments = run
    figures, rig = load_figures(), load_rig()
    for experiment_id in KNOWN_IDS:
        spec = load_experiment(catalogue / f"{experiment_id}.toml", figures=figures)
        expected = known_verdicts(spec, figures, known_metrics(spec, rig["amplifier.torque_limit"]))
        got = [(c["figure"], c["metric"], c["verdict"]) for c in experiments[experiment_id]["criteria"]]
        assert got == expected, experiment_id
        assert experiments[experiment_id]["health"]["verdict"] == "pass"
