"""Hostile and absurd input across every command: exit 2, the file, key or option named, and
nothing written -- found before any simulation (the same rules as test_bad_input_table: the
calibration, the task runner and the executors raise if reached).

A run folder made once by a real run (``finished_run``) is copied for the ``report`` cases.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from hardening_data import OK, RIG, S3, SWEEP

DEEP = 200_000


def _catalogue(tmp: Path, text: str = S3) -> Path:
    (tmp / "catalogue").mkdir(exist_ok=True)
    (tmp / "catalogue" / "bad.toml").write_text(text)
    return tmp / "catalogue"


def _suite(tmp: Path, *extra, text: str = S3) -> list:
    return ["run-suite", "--catalogue", _catalogue(tmp, text), "--out", tmp / "run", *extra]


def _experiment(edit_from: str, edit_to: str, *named: str):
    """A case: the test experiment with one edit, run by run-suite."""
    assert edit_from in S3, edit_from
    return lambda tmp: (_suite(tmp, text=S3.replace(edit_from, edit_to, 1)), ["bad.toml", *named])


def _rig(edit_from: str, edit_to: str, *named: str):
    """A case: the thesis rig file with one edit, given as --rig."""
    assert edit_from in RIG, edit_from

    def build(tmp: Path):
        (tmp / "rig.toml").write_text(RIG.replace(edit_from, edit_to, 1))
        return _suite(tmp, "--rig", tmp / "rig.toml"), ["rig.toml", *named]
    return build


def _write(path: Path, data: bytes | str) -> Path:
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def _nested(depth: int = DEEP) -> bytes:
    return b'{"schema": 2, "x": ' + b"[" * depth + b"]" * depth + b"}"


def _scrambled_history(path: Path) -> Path:
    """A history of the right schema whose pages after the first are noise."""
    from hilqual import store

    connection = store.connect(path)
    with connection:
        connection.executemany("INSERT INTO runs (run_id, started_at, finished_at, rig_name, "
                               "rig_sha256, rig_file_sha256, catalogue_sha256, seeds, partial, "
                               "overrides, gate, exit_code) VALUES (?, '', '', '', '', '', '', "
                               "'[0]', 0, '{}', 'pass', 0)", [(f"r{i}",) for i in range(300)])
    connection.close()
    data = bytearray(path.read_bytes())
    page = 4096
    noise = bytes((i * 131 + 7) % 256 for i in range(len(data) - page))
    data[page:] = noise
    path.write_bytes(bytes(data))
    return path


def _recordings(tmp: Path, *, fifo: bool = False, manifest_folder: bool = False) -> str:
    folder = tmp / "recordings"
    folder.mkdir()
    if fifo:
        os.mkfifo(folder / "S3-speed-step-short.csv")
    else:
        (folder / "S3-speed-step-short.csv").write_text("time_s,speed_meas_a_rad_s\n0,0\n")
    if manifest_folder:
        (folder / "manifest.json").mkdir()
    return f"traces:{folder}"


def _run_copy(tmp: Path, edit=None) -> Path:
    """A copy of the finished run folder in ``tmp/run``, ``edit(folder)`` applied."""
    shutil.copytree(FINISHED["run"], tmp / "run", symlinks=True)
    if edit is not None:
        edit(tmp / "run")
    return tmp / "run"


def _edit_results(change):
    def edit(folder: Path) -> None:
        document = json.loads((folder / "results.json").read_text())
        change(document)
        (folder / "results.json").write_text(json.dumps(document))
    return edit


def _trace_outside(document: dict) -> None:
    document["experiments"][0]["traces"] = ["../outside.csv"]


def _trace(folder: Path) -> Path:
    return next(p for p in sorted(folder.iterdir()) if p.suffix in (".parquet", ".csv"))


def _trace_to_a_system_file(folder: Path) -> None:
    trace = _trace(folder / "traces")
    trace.unlink()
    trace.symlink_to("/etc/passwd")


def _outside_file(tmp: Path) -> Path:
    shutil.copy(_trace(FINISHED["run"] / "traces"), tmp / "outside.csv")
    return tmp


#: case -> build(tmp) -> (argv, substrings the error names)
CASES = {
    # ------------------------------------------------------------ documents nested absurdly
    "baseline_nested_200000_deep": lambda tmp: (
        _suite(tmp, "--baseline", _write(tmp / "b.json", _nested())),
        ["b.json", "--baseline", "nested"]),
    "report_results_nested_200000_deep": lambda tmp: (
        ["report", _run_copy(tmp, lambda f: _write(f / "results.json", _nested()))],
        ["results.json", "nested"]),
    # ------------------------------------------------------------ executors and counts
    "scheduler_only_colons": lambda tmp: (_suite(tmp, "--scheduler", "::::"),
                                          ["--scheduler", "'::::'"]),
    "scheduler_port_not_a_number": lambda tmp: (_suite(tmp, "--scheduler", "tcp://host:port"),
                                                ["--scheduler", "'tcp://host:port'"]),
    "jobs_absurd": lambda tmp: (_suite(tmp, "--jobs", "100000"), ["--jobs", "at most"]),
    "seeds_a_billion": lambda tmp: (_suite(tmp, "--seeds", "1000000000"),
                                    ["--seeds", "at most"]),
    "seeds_zero": lambda tmp: (_suite(tmp, "--seeds", "0"), ["--seeds", "--seed 0"]),
    "seed_beyond_the_generator": lambda tmp: (_suite(tmp, "--seed", str(2 ** 64)),
                                              ["--seed", "at most"]),
    "linearize_seed_negative": lambda tmp: (["linearize", "S3-speed-step-short", "--catalogue",
                                             _catalogue(tmp), "--seed", "-1"],
                                            ["--seed", "non-negative"]),
    "linearize_samples_a_billion": lambda tmp: (["linearize", "S3-speed-step-short",
                                                 "--catalogue", _catalogue(tmp), "--samples",
                                                 "1000000000"], ["--samples", "at most"]),
    "sweep_samples_absurd": lambda tmp: (["sweep", _write(tmp / "sweep.toml", SWEEP), "--out",
                                          tmp / "o", "--samples", "1000000000000"],
                                         ["--samples", "at most"]),
    "sweep_jobs_absurd": lambda tmp: (["sweep", _write(tmp / "sweep.toml", SWEEP), "--out",
                                       tmp / "o", "--jobs", "100000"], ["--jobs", "at most"]),
    # ------------------------------------------------------------ histories
    "history_scrambled_pages": lambda tmp: (
        _suite(tmp, "--history", _scrambled_history(tmp / "h.sqlite")),
        ["h.sqlite", "--history", "malformed"]),
    "history_command_scrambled_pages": lambda tmp: (
        ["history", "--history", _scrambled_history(tmp / "h.sqlite")],
        ["h.sqlite", "--history", "malformed"]),
    "history_command_missing_file": lambda tmp: (["history", "--history", tmp / "none.sqlite"],
                                                 ["none.sqlite", "--history", "no such file"]),
    "history_command_a_folder": lambda tmp: (["history", "--history", _mkdir(tmp / "h.sqlite")],
                                             ["h.sqlite", "--history", "folder"]),
    # ------------------------------------------------------------ recorded runs
    "recording_is_a_fifo": lambda tmp: (_suite(tmp, "--rig", _recordings(tmp, fifo=True)),
                                        ["S3-speed-step-short.csv", "FIFO"]),
    "recordings_manifest_is_a_folder": lambda tmp: (
        _suite(tmp, "--rig", _recordings(tmp, manifest_folder=True)),
        ["manifest.json", "folder"]),
    # ------------------------------------------------------------ experiment values
    "oil_below_absolute_zero": _experiment('supply = "off"',
                                           'supply = "off"\noil_temperature = "-300 degC"',
                                           "setup.oil_temperature", "absolute zero"),
    "oil_temperature_in_kelvin_below_zero": _experiment(
        'supply = "off"', 'supply = "off"\noil_temperature = "-1 K"',
        "setup.oil_temperature", "absolute zero"),
    "seed_true": _experiment('duration = "3 s"', 'duration = "3 s"\nseed = true', "'seed'"),
    "seed_beyond_64_bits": _experiment('duration = "3 s"',
                                       'duration = "3 s"\nseed = 99999999999999999999999',
                                       "'seed'"),
    "span_zero": _experiment('span = "0.5 s"', 'span = "0 s"', "span"),
    "environment_negative_mass": lambda tmp: (
        ["run", "C1-flow-to-pressure-30000lb", "--set", "environment.mass=-1000 lb", "--out",
         tmp / "run"], ["C1-flow-to-pressure-30000lb.toml", "'mass'", "must be positive"]),
    "environment_negative_area": lambda tmp: (
        ["run", "C1-flow-to-pressure-30000lb", "--set", "environment.area_cap=-1 m^2", "--out",
         tmp / "run"], ["C1-flow-to-pressure-30000lb.toml", "'area_cap'", "must be positive"]),
    # ------------------------------------------------------------ rig values
    "rig_initial_temperature_below_absolute_zero": _rig(
        'value = "30 degC"', 'value = "-300 degC"', "thermal.initial_temperature",
        "-40.0 degC"),
    "rig_negative_hose_volume": _rig('value = "1.2e-4 m^3"', 'value = "-1.2e-4 m^3"',
                                     "hose.volume"),
    # ------------------------------------------------------------ paths
    "catalogue_name_5000_characters": lambda tmp: (
        ["run-suite", "--catalogue", "c" * 5000, "--out", tmp / "run"],
        ["--catalogue", "too long"]),
    "stimuli_export_into_a_file": lambda tmp: (["stimuli", "export", _write(tmp / "out", ""),
                                                "--catalogue", _catalogue(tmp)],
                                               ["out", "DIR", "not a folder"]),
    "report_trace_outside_the_run_folder": lambda tmp: (
        ["report", _run_copy(_outside_file(tmp), _edit_results(_trace_outside))],
        ["results.json", "experiments[0].trace", "outside the run folder"]),
    "report_trace_a_link_to_a_system_file": lambda tmp: (
        ["report", _run_copy(tmp, _trace_to_a_system_file)],
        ["results.json", "symbolic link", "/etc/passwd"]),
}



def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


#: the run folder made by the first test that needs it (module fixture ``finished_run``)
FINISHED: dict[str, Path] = {}


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    from hilqual.cli import main

    folder = tmp_path_factory.mktemp("finished")
    code = main(["run-suite", "--catalogue", str(OK), "-k", "S3", "--seeds", "1", "--no-report",
                 "--out", str(folder / "run"), "--history", str(folder / "h.sqlite")])
    assert code == 0
    FINISHED["run"] = folder / "run"
    return folder / "run"


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_input_exits_2_names_it_and_writes_nothing(case, refused, finished_run):
    refused(CASES[case])
