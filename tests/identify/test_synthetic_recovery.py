"""Synthetic recovery (issue 13's first must-show): perturb declared parameters of the twin by
known factors, record the perturbed twin as a lab records its rig, make the figures from that
run (``run --rig traces:DIR`` → ``identify --figures-from``), identify from the nominal rig.

- Truth: bulk modulus × 0.8, breakaway ratio × 1.2, compensator lag × 1.5, heat capacity × 1.5,
  run with the nominal rig's controller tables (as every identification candidate is: the
  tables a lab calibrated on the rig as it was, :mod:`hilqual.sweep.task`).
- Figures: P4 (chirp with flow: bandwidth, roll-off) and Z2 (zero-flow steps: settling,
  overshoot up and down) measured on the recordings, ±0.5 % bands.  The runs use the
  recordings' noise seed (seed 0 of each experiment), so the figures are noise-free relative to
  the candidates (common random numbers); 0.5 % is a band the metrics of a 5 % parameter error
  leave (bulk modulus: overshoot up moves 0.7 % per 1 %; compensator lag: roll-off 0.2 % per 1 %).
- The three first move those metrics; the heat capacity does not (a 16 s record warms the oil by
  ~0.5 K): it must be reported *not determined*, whatever value it ends at.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from hilqual.catalogue.loader import load_experiment
from hilqual.cli import main
from hilqual.identify import load_identify_spec, run_identification
from hilqual.qualify.figures import load_figures
from hilqual.rig import calibrated_tables, load_rig
from hilqual.suite.runner import run_experiment, write_trace

from identify_helpers import CATALOGUE

TRUTH = {"rig.hose.bulk_modulus": 0.8, "rig.gear_motor.breakaway_ratio": 1.2,
         "rig.valve.compensator_time_constant": 1.5, "rig.thermal.heat_capacity": 1.5}
IDENTIFIABLE = ("rig.hose.bulk_modulus", "rig.gear_motor.breakaway_ratio",
                "rig.valve.compensator_time_constant")
EXPERIMENTS = ("P4-pressure-chirp-flow", "Z2-pressure-steps-zero-flow",
               "Z1-pressure-chirp-zero-flow")


def _record_truth(folder) -> dict[str, float]:
    nominal = load_rig()
    tables = calibrated_tables(nominal)
    truth = {key: nominal[key[4:]] * factor for key, factor in TRUTH.items()}
    rig = nominal.with_overrides({key[4:]: f"{value!r} {unit}" for (key, value), unit in
                                  zip(truth.items(), ("Pa", "dimensionless", "s", "J/K"))})
    folder.mkdir()
    for name in EXPERIMENTS:
        experiment = load_experiment(CATALOGUE / f"{name}.toml")
        run = run_experiment(experiment, rig, seed=int(experiment.seed), tables=tables)
        write_trace(run.trace, folder / f"{name}.csv")
    return truth


@pytest.mark.slow
def test_synthetic_recovery(tmp_path):
    truth = _record_truth(tmp_path / "recordings")
    code = main(["run", *EXPERIMENTS, "--rig", f"traces:{tmp_path / 'recordings'}",
                 "--no-report", "--out", str(tmp_path / "measured")])
    assert code in (0, 1)       # the recordings fail H1 as the twin does: a finding, not input
    figures = tmp_path / "measured.toml"
    assert main(["identify", "--figures-from", str(tmp_path / "measured" / "results.json"),
                 "--figures-out", str(figures), "--tolerance", "0.005"]) == 0
    assert load_figures(figures)["Z2"].check[1].band.tolerance == 0.005
    spec = tmp_path / "recover.toml"
    spec.write_text(textwrap.dedent(f'''
        title = "synthetic recovery"
        figures = "{figures}"
        catalogue = "{CATALOGUE}"
        training = ["Z2", "P4"]
        held_out = ["Z1"]
        seeds = [0]
        held_out_seeds = [0]
        budget = 240
        [parameters]
        {chr(10).join(f'"{key}" = {{}}' for key in TRUTH)}
    '''), encoding="utf-8")
    run = run_identification(load_identify_spec(spec), tmp_path / "out", jobs=2)
    found = {p["key"]: p for p in run.summary["parameters"]}
    for key in IDENTIFIABLE:
        assert found[key]["determined"], key
        # 5 %: the bar; the identified values sit within 2.5 % of the truth here
        np.testing.assert_allclose(found[key]["identified"], truth[key], rtol=0.05, err_msg=key)
    assert not found["rig.thermal.heat_capacity"]["determined"]
    assert run.summary["objective"]["best"] < 0.05 * run.summary["objective"]["prior"]
    identified = load_rig(run.summary["files"]["rig"])
    np.testing.assert_allclose(identified["hose.bulk_modulus"], found["rig.hose.bulk_modulus"]["identified"],
                               rtol=1e-12)
