"""Malformed input across catalogue, rig, overrides, outputs, traces and sweeps: exit 2, the
file and the key named, found before any simulation, and nothing written.

Each case builds its input in a fresh folder and runs the command line in-process (the same
``hilqual.cli.main`` as the console script).  Simulation is forbidden while it runs: the
calibration, the task runner and the executors raise if reached, so an input error found
late fails the test.  "Nothing written": the folder holds exactly the files the case made.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from hardening_data import RIG, S3, SWEEP



def _catalogue(tmp: Path, text: str = S3, name: str = "bad.toml") -> Path:
    folder = tmp / "catalogue"
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text) if isinstance(text, str) else (folder / name).write_bytes(text)
    return folder


def _suite(tmp: Path, *extra, text=S3) -> list:
    return ["run-suite", "--catalogue", _catalogue(tmp, text), "--out", tmp / "run", *extra]


def _experiment(edit_from: str, edit_to: str):
    """A case: the test experiment with one edit, run by run-suite."""
    assert edit_from in S3, edit_from
    return lambda tmp: (_suite(tmp, text=S3.replace(edit_from, edit_to, 1)), ["bad.toml"])


def _fifo(tmp: Path, name: str) -> Path:
    os.mkfifo(tmp / name)
    return tmp / name


def _rig_file(tmp: Path, edit_from: str | None = None, edit_to: str = "") -> Path:
    text = RIG if edit_from is None else RIG.replace(edit_from, edit_to, 1)
    assert edit_from is None or edit_from in RIG, edit_from
    (tmp / "rig.toml").write_text(text)
    return tmp / "rig.toml"


def _sweep(tmp: Path, edit_from: str | None = None, edit_to: str = "", *extra) -> list:
    text = SWEEP if edit_from is None else SWEEP.replace(edit_from, edit_to, 1)
    assert edit_from is None or edit_from in SWEEP, edit_from
    (tmp / "sweep.toml").write_text(text)
    return ["sweep", tmp / "sweep.toml", "--out", tmp / "sweep-out", *extra]


def _csv(tmp: Path, rows: dict) -> Path:
    path = tmp / "trace.csv"
    lines = [",".join(rows)] + [",".join(repr(float(v)) for v in values)
                                for values in zip(*rows.values())]
    path.write_text("\n".join(lines) + "\n")
    return path


def _analyze(path, *extra) -> list:
    return ["analyze", path, "--input", "u", "--output", "y", "--kind", "step", *extra]


_T = np.arange(0.0, 1.0, 0.001)
_STEP = (_T > 0.2).astype(float)

#: case -> build(tmp) -> (argv, substrings the error names: the file and the key)
CASES = {
    # ------------------------------------------------------------------ catalogue files
    "catalogue_not_utf8": lambda tmp: (_suite(tmp, text=S3.replace(
        "settling", "settling \N{DEGREE SIGN}C", 1).encode("latin-1")), ["bad.toml", "not UTF-8",
                                                                        "line 2"]),
    "catalogue_fifo": lambda tmp: (["run-suite", "--catalogue", _fifo(_catalogue(tmp), "x.toml")
                                    .parent, "--out", tmp / "run"], ["x.toml", "FIFO"]),
    "id_with_newline": lambda tmp: (_suite(tmp, text=S3.replace(
        'id = "S3-speed-step-short"', 'id = "S3-speed-step-short\\n"')), ["bad.toml", "'id'"]),
    "duration_absurd": lambda tmp: (_suite(tmp, text=S3.replace(
        'duration = "3 s"', 'duration = "1e9 s"')), ["bad.toml", "'duration'", "1200 s"]),
    "duration_bad_unit_text": lambda tmp: (_suite(tmp, text=S3.replace(
        'duration = "3 s"', 'duration = "1.6 s*((("')), ["bad.toml", "'duration'", "unknown unit"]),
    "unit_power_overflow": _experiment('final = "-0.1 normalized"', 'final = "-0.1 psi^1e9"'),
    "unit_division_by_zero": _experiment('at = "1 s"', 'at = "1 s/0"'),
    "top_level_key_misspelt": lambda tmp: (_suite(tmp, text=S3.replace(
        'notes =', 'nots =')), ["bad.toml", "'nots'", "did you mean 'notes'"]),
    "setup_key_misspelt": lambda tmp: (_suite(tmp, text=S3.replace(
        'supply = "off"', 'suply = "off"')), ["bad.toml", "setup.suply", "did you mean 'supply'"]),
    "metric_name_with_newline": lambda tmp: (_suite(tmp, text=S3.replace(
        'name = "delay_s"', 'name = "delay_s\\n"')), ["bad.toml", "metrics[1].name"]),
    "column_with_newline": lambda tmp: (_suite(tmp, text=S3.replace(
        'output = "speed_meas_a_rad_s"', 'output = "speed_meas_a_rad_s\\n"', 1)),
        ["bad.toml", "metrics[0].output"]),
    "criterion_band_nan": lambda tmp: (_suite(tmp, text=S3 + '[[criteria]]\nfigure = "S4"\n'
                                              'metric = "delay_s"\nband = { at_most = nan }\n'),
                                       ["bad.toml", "criteria[2].band", "finite"]),
    "no_figure_but_a_figure_criterion": lambda tmp: (_suite(tmp, text=S3.replace(
        'figures = ["S3", "S4"]\n', "")), ["bad.toml", "criteria[0].figure"]),
    # ------------------------------------------------------------------ rig files
    "rig_fifo": lambda tmp: (_suite(tmp, "--rig", _fifo(tmp, "rig.toml")), ["rig.toml"]),
    "rig_not_utf8": lambda tmp: (_suite(tmp, "--rig", _write_bytes(
        tmp / "rig.toml", RIG.replace("thesis appendix", "th\N{LATIN SMALL LETTER E WITH ACUTE}sis",
                                      1).encode("latin-1"))), ["rig.toml", "UTF-8"]),
    "rig_bad_unit_text": lambda tmp: (_suite(tmp, "--rig", _rig_file(
        tmp, 'value = "19.5 N*m"', 'value = "19.5 N*m((("')),
        ["rig.toml", "amplifier.torque_limit", "unknown unit"]),
    "rig_negative_inertia": lambda tmp: (_suite(tmp, "--rig", _rig_file(
        tmp, 'value = "9.9e-3 kg*m^2"', 'value = "-9.9e-3 kg*m^2"')),
        ["rig.toml", "motor.rotor_inertia"]),
    # ------------------------------------------------------------------ --set overrides
    "set_unknown_rig_key": lambda tmp: (_suite(tmp, "--set", "hose.length=1 m"),
                                        ["gatech-2005.toml", "'hose.length'",
                                         "did you mean 'hose.volume'", "the keys of [hose]"]),
    "set_unknown_rig_key_prefixed": lambda tmp: (_suite(tmp, "--set", "rig.hose.volum=1e-4 m^3"),
                                                 ["gatech-2005.toml", "hose.volum",
                                                  "did you mean 'hose.volume'"]),
    "set_valve_key_misspelt": lambda tmp: (_suite(tmp, "--set", "valve.comand=6"),
                                           ["valve.comand", "did you mean 'valve.command'"]),
    "set_unknown_section": lambda tmp: (_suite(tmp, "--set", "enviroment.mass=1000 lb"),
                                        ["bad.toml", "enviroment.mass",
                                         "did you mean 'environment'"]),
    "set_rig_bad_unit": lambda tmp: (_suite(tmp, "--set", "amplifier.torque_limit=9.75 N*m)"),
                                     ["gatech-2005.toml", "amplifier.torque_limit"]),
    "set_duration_absurd": lambda tmp: (_suite(tmp, "--set", "duration=1e9 s"),
                                        ["bad.toml", "duration", "1200 s"]),
    "set_negative_supply_flow": lambda tmp: (_suite(tmp, "--set", "setup.supply_flow=-1 gpm"),
                                             ["bad.toml", "setup.supply_flow"]),
    "seed_negative": lambda tmp: (_suite(tmp, "--seed", "-5"), ["--seeds", "non-negative"]),
    "seeds_repeated": lambda tmp: (_suite(tmp, "--seeds", "0,0"), ["--seeds", "distinct"]),
    "history_wait_negative": lambda tmp: (_suite(tmp, "--history-wait", "-1"),
                                          ["--history-wait"]),
    "k_selects_nothing": lambda tmp: (_suite(tmp, "-k", "S3-speed-stpe"),
                                      ["-k", "did you mean 'S3-speed-step-short'"]),
    "run_unknown_id": lambda tmp: (["run", "S3-speed-step-shrt", "--catalogue", _catalogue(tmp),
                                    "--out", tmp / "run"],
                                   ["'ID'", "did you mean 'S3-speed-step-short'"]),
    # ------------------------------------------------------------------ outputs
    "out_is_a_file": lambda tmp: (_touch(tmp / "run") and _suite(tmp),
                                  ["run", "--out", "not a folder"]),
    "out_under_a_file": lambda tmp: (["run-suite", "--catalogue", _catalogue(tmp), "--out",
                                      _touch(tmp / "file") / "run"], ["--out", "cannot be created"]),
    "out_traces_is_a_link": lambda tmp: (_suite(_link(tmp, "run/traces")),
                                         ["traces", "--out", "symbolic link"]),
    "history_not_a_database": lambda tmp: (_suite(tmp, "--history", _write_bytes(
        tmp / "h.sqlite", b"not sqlite at all " * 100)), ["h.sqlite", "--history", "not a"]),
    "history_other_schema": lambda tmp: (_suite(tmp, "--history", _schema_1(tmp / "h.sqlite")),
                                         ["h.sqlite", "--history", "schema 1"]),
    "history_cannot_be_created": lambda tmp: (_suite(tmp, "--history", _touch(tmp / "file") /
                                                     "h.sqlite"), ["h.sqlite", "--history",
                                                                   "cannot be created"]),
    "history_is_a_folder": lambda tmp: (_suite(tmp, "--history", _mkdir(tmp / "h.sqlite")),
                                        ["h.sqlite", "--history", "not a regular file"]),
    "baseline_is_a_folder": lambda tmp: (_suite(tmp, "--baseline", _mkdir(tmp / "b.json")),
                                         ["b.json", "--baseline", "folder"]),
    "baseline_fifo": lambda tmp: (_suite(tmp, "--baseline", _fifo(tmp, "b.json")),
                                  ["b.json", "--baseline", "FIFO"]),
    "baseline_not_json": lambda tmp: (_suite(tmp, "--baseline", _write_bytes(
        tmp / "b.json", b"\xff\xfe not json")), ["b.json", "--baseline"]),
    "baseline_a_json_list": lambda tmp: (_suite(tmp, "--baseline", _write_bytes(
        tmp / "b.json", b"[1, 2]")), ["b.json", "--baseline", "JSON object"]),
    "baseline_schema_1": lambda tmp: (_suite(tmp, "--baseline", _write_bytes(
        tmp / "b.json", json.dumps({"schema": 1}).encode())), ["b.json", "--baseline"]),
    # ------------------------------------------------------------------ traces (analyze)
    "mat_empty": lambda tmp: (_analyze(_touch(tmp / "t.mat")), ["t.mat", "empty"]),
    "mat_simulink_without_values": lambda tmp: (_analyze(_mat(tmp, {"out": {
        "time": _T, "signals": {"label": "y", "dimensions": 1}}}), "--time", "time"),
        ["t.mat", "out.signals(1).values"]),
    "csv_huge_values": lambda tmp: (_analyze(_csv(tmp, {"time_s": _T, "u": _STEP,
                                                        "y": _STEP * 1e308})),
                                    ["trace.csv", "'y'", "beyond"]),
    "csv_nan_in_input": lambda tmp: (_analyze(_csv(tmp, {"time_s": _T, "u": np.where(
        _T > 0.5, np.nan, _STEP), "y": _STEP})), ["trace.csv", "'u'", "NaN"]),
    "csv_fifo": lambda tmp: (_analyze(_fifo(tmp, "trace.csv")), ["trace.csv", "regular file"]),
    "csv_missing_column": lambda tmp: (_analyze(_csv(tmp, {"time_s": _T, "u": _STEP})),
                                       ["trace.csv", "'y'"]),
    "csv_time_not_increasing": lambda tmp: (_analyze(_csv(tmp, {"time_s": _T[::-1], "u": _STEP,
                                                                "y": _STEP})),
                                            ["trace.csv", "time_s"]),
    # ------------------------------------------------------------------ sweep specs
    "sweep_band_nan": lambda tmp: (_sweep(tmp, "at_most = 0.05", "at_most = nan"),
                                   ["sweep.toml", "criteria.0.band", "finite"]),
    "sweep_low_nan": lambda tmp: (_sweep(tmp, "low = 0.4e9", "low = nan"),
                                  ["sweep.toml", "rig.hose.bulk_modulus", "finite"]),
    "sweep_unknown_rig_parameter": lambda tmp: (_sweep(tmp, "rig.hose.bulk_modulus",
                                                       "rig.hose.bulk_modulu"),
                                                ["sweep.toml", "rig.hose.bulk_modulu",
                                                 "did you mean 'rig.hose.bulk_modulus'"]),
    "sweep_unknown_experiment_key": lambda tmp: (_sweep(tmp, '"rig.hose.bulk_modulus"',
                                                        '"setup.suply"'),
                                                 ["sweep.toml", "setup.suply",
                                                  "did you mean 'supply'"]),
    "sweep_unknown_experiment": lambda tmp: (_sweep(tmp, '"S3-speed-step"', '"S9-nothing"'),
                                             ["sweep.toml", "experiment", "S9-nothing"]),
    "sweep_spec_fifo": lambda tmp: (["sweep", _fifo(tmp, "sweep.toml"), "--out", tmp / "o"],
                                    ["sweep.toml", "FIFO"]),
    "sweep_spec_not_utf8": lambda tmp: (["sweep", _write_bytes(
        tmp / "sweep.toml", ("title = \"b\N{LATIN SMALL LETTER E WITH ACUTE}\"\n" + SWEEP)
        .encode("latin-1")), "--out", tmp / "o"], ["sweep.toml", "UTF-8"]),
    "sweep_zero_samples": lambda tmp: (_sweep(tmp, None, "", "--samples", "0"), ["--samples"]),
    "sweep_negative_seed": lambda tmp: (_sweep(tmp, None, "", "--seed", "-1"), ["--seed"]),
    "sweep_out_is_a_file": lambda tmp: (["sweep", _write_bytes(tmp / "sweep.toml",
                                                               SWEEP.encode()),
                                         "--out", _touch(tmp / "o")], ["o", "--out"]),
    "sweep_traces_is_a_link": lambda tmp: (["sweep", _write_bytes(tmp / "sweep.toml",
                                                                  SWEEP.encode()),
                                            "--out", _link(tmp, "o/traces") / "o",
                                            "--keep-traces"], ["traces", "--out"]),
}


def _write_bytes(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _touch(path: Path) -> Path:
    path.write_text("")
    return path


def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


def _link(tmp: Path, name: str) -> Path:
    """``tmp/name`` as a link to a folder elsewhere; returns ``tmp`` (the run folder's parent)."""
    (tmp / "elsewhere").mkdir(exist_ok=True)
    (tmp / name).parent.mkdir(parents=True, exist_ok=True)
    (tmp / name).symlink_to(tmp / "elsewhere")
    return tmp


def _schema_1(path: Path) -> Path:
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE runs (run_id TEXT)")
    db.commit()
    db.close()
    return path


def _mat(tmp: Path, content: dict) -> Path:
    scipy.io.savemat(tmp / "t.mat", content)
    return tmp / "t.mat"


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_exits_2_names_file_and_key_and_writes_nothing(case, refused):
    refused(CASES[case])


def test_the_table_holds_at_least_40_cases():
    assert len(CASES) >= 40
