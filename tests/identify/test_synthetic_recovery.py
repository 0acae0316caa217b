"""Synthetic recovery: perturb declared parameters of the twin by
known factors, record the perturbed twin as a lab records its rig, make the figures from that
run (``run --rig traces:DIR`` → ``identify --figures-from``), identify from the nominal rig.

- Truth: bulk modulus × 0.8, breakaway ratio × 1.2, compensator lag × 1.5, heat capacity × 1.5,
  run with the nominal rig's controller tables (as every identification candidate is: the
  tables a lab calibrated on the rig as it was, :mod:`hilqual.sweep.task`).
- The rig: the thesis rig with its sensors quiet and unquantised (no pressure noise, spectral
  lines or drift; ADC and speed words 1e-6 of theirs), for the recordings and the candidates
  alike.  With them on, a metric read off a noisy or quantised record moves in steps as a
  parameter moves (Z2's overshoot by 1.6 points for a 0.5 % change of bulk modulus, P4's
  roll-off by 0.4 dB/decade): the objective is rough at the scale of 0.5 % bands, and whether
  CMA-ES finds the truth in its budget is luck.  This test is the identification's known
  answer on a smooth twin; the thesis-figure run (experiments/identify/) keeps the noise.
- Figures: the two pressure chirps, P4 (with flow: bandwidth, roll-off) and Z1 (zero flow:
  bandwidth, second-order fit), measured on the recordings, ±0.5 % bands; Z2 (zero-flow steps)
  held out.  Even on the quiet rig Z2's overshoots step by ~1.3 points as bulk modulus moves
  (some discrete event of the record, not traced down), so they do not train.  0.5 % is a band the metrics of a 5 %
  parameter error leave (bulk modulus: P4's bandwidth moves 0.8 % per 1 %).
- Bulk modulus and compensator lag move the chirps' metrics: determined, within 5 % (found
  +2.4 % and +1.8 %).  The breakaway ratio barely does at chirp amplitudes (reported not
  determined here: standard error 0.29 of its range); the heat capacity not at all (a 16 s
  record warms the oil by ~0.5 K): it must be reported *not determined*, whatever value it
  ends at.  A parameter reported determined must be within 5 % of its truth.
- Budget 160 evaluations: on the quiet rig the search has its best point by evaluation 100
  (at 80 the bulk modulus is still 6.7 % off), and 240 end at the same point, the same
  parameters determined.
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
#: what the two chirps must determine: the hose's compliance and the compensator's lag (the
#: breakaway ratio moves them little at chirp amplitudes: determined or not, it is judged by the
#: 5 % rule; the heat capacity cannot be, see the module doc)
IDENTIFIABLE = ("rig.hose.bulk_modulus", "rig.valve.compensator_time_constant")
EXPERIMENTS = ("P4-pressure-chirp-flow", "Z2-pressure-steps-zero-flow",
               "Z1-pressure-chirp-zero-flow")
#: sensors quiet and unquantised (module doc)
QUIET = {("sensors", "pressure_noise"): "0", ("sensors", "line_24hz"): "0",
         ("sensors", "line_75hz"): "0", ("sensors", "drift_noise"): "0",
         ("sensors", "adc_resolution"): "0.0916e-6 psi",
         ("amplifier", "speed_resolution"): "0.0192e-6 rad/s"}


def _quiet_rig(path):
    """The thesis rig file with :data:`QUIET`'s values (their ranges and fitted_to dropped)."""
    import tomlkit

    from hilqual.paths import RIGS_DIR

    document = tomlkit.parse((RIGS_DIR / "gatech-2005.toml").read_text(encoding="utf-8"))
    for (section, key), value in QUIET.items():
        document[section][key] = {"value": value, "source": "synthetic recovery: a quiet sensor"}
    path.write_text(tomlkit.dumps(document), encoding="utf-8")
    return path


def _record_truth(folder, rig_file) -> dict[str, float]:
    nominal = load_rig(rig_file)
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
    rig_file = _quiet_rig(tmp_path / "quiet.toml")
    truth = _record_truth(tmp_path / "recordings", rig_file)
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
        rig = "{rig_file}"
        training = ["P4", "Z1"]
        held_out = ["Z2"]
        seeds = [0]
        held_out_seeds = [0]
        budget = 160
        [parameters]
        {chr(10).join(f'"{key}" = {{}}' for key in TRUTH)}
    '''), encoding="utf-8")
    run = run_identification(load_identify_spec(spec), tmp_path / "out", jobs=2)
    found = {p["key"]: p for p in run.summary["parameters"]}
    for key in TRUTH:  # recovered within 5 %, or reported not determined
        if found[key]["determined"]:
            np.testing.assert_allclose(found[key]["identified"], truth[key], rtol=0.05, err_msg=key)
    for key in IDENTIFIABLE:
        # the chirps' own parameters: determined, within 5 % (here within 2.5 %)
        assert found[key]["determined"], key
    assert not found["rig.thermal.heat_capacity"]["determined"]
    assert run.summary["objective"]["best"] < 0.05 * run.summary["objective"]["prior"]
    identified = load_rig(run.summary["files"]["rig"])
    np.testing.assert_allclose(identified["hose.bulk_modulus"], found["rig.hose.bulk_modulus"]["identified"],
                               rtol=1e-12)
