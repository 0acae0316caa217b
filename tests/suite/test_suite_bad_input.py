"""Malformed catalogue, figure and command-line input: exit 2, named file/experiment/key, nothing run.

The command line runs in this process (``hilqual.cli.main``, as ``python -m hilqual.cli``
runs it) with every way to simulate forbidden, so "nothing ran" is checked where it would
happen, not only by the files left behind; one case runs it as a subprocess, exit code and
all.
"""

import subprocess

import pytest

from suite_helpers import DATA, hilqual

GOOD = (DATA / "ok" / "K3-speed-chirp-short.toml").read_text()
ID = "K3-speed-chirp-short"


CASES = {
    "unknown_key": (lambda s: s.replace('duration = "11 s"', 'duration = "11 s"\ncolour = "red"'),
                    ID, "colour"),
    "missing_unit": (lambda s: s.replace('duration = "11 s"', 'duration = "11"'), ID, "duration"),
    "wrong_dimension": (lambda s: s.replace('offset = "-0.1 normalized"', 'offset = "-0.1 psi"'),
                        ID, "offset"),
    "negative_duration": (lambda s: s.replace('duration = "11 s"', 'duration = "-11 s"'), ID,
                          "duration"),
    "chirp_above_nyquist": (lambda s: s.replace('f1 = "30 Hz"', 'f1 = "800 Hz"'), ID, "f1"),
    "missing_figure": (lambda s: s.replace('figures = ["K3", "S2"]', 'figures = ["K3", "S9"]'),
                       ID, "figures"),
    "toml_syntax": (lambda s: s.replace('duration = "11 s"', 'duration = "11 s'), ID, "duration"),
    "unknown_rig": (lambda s: s.replace('duration = "11 s"', 'duration = "11 s"\nrig = "no-such-rig"'),
                    ID, "rig"),
    "criterion_metric_missing": (lambda s: s.replace('metric = "torque_share_at_bandwidth_pct"',
                                                     'metric = "settling_time_s"'), ID, "criteria"),
    "band_widened": (lambda s: s + '\n[[criteria]]\nfigure = "K3"\nmetric = "bandwidth_90deg_hz"\n'
                     'band = { at_least = 5.0 }\n', ID, "band"),
    "window_after_end": (lambda s: s.replace('output = "speed_meas_a_rad_s"',
                                             'output = "speed_meas_a_rad_s"\nwindow = ["1 s", "20 s"]', 1),
                         ID, "window"),
    # caught when the catalogue loads, not while running
    "misspelt_trace_column": (lambda s: s.replace('output = "speed_meas_a_rad_s"',
                                                  'output = "speed_mes_a_rad_s"', 1),
                              ID, "metrics[0].output"),
    "misspelt_metric_kind": (lambda s: s.replace('kind = "chirp"\ninput', 'kind = "chrip"\ninput', 1),
                             ID, "metrics[0].kind"),
    "misspelt_option": (lambda s: s.replace('options = { at_metric = "bandwidth_90deg_hz" }',
                                            'options = { at_metrc = "bandwidth_90deg_hz" }'),
                        ID, "metrics[1].options.at_metrc"),
}


@pytest.fixture
def run_cli(tmp_path, monkeypatch, capsys, no_simulation):
    """``run_cli(*args)``: the command line in-process in ``tmp_path`` (CI=1), reaching no
    calibration, task or executor (``no_simulation``); returns a CompletedProcess of its exit
    code and output."""
    from hilqual.cli import main

    def _run(*args):
        monkeypatch.chdir(tmp_path)
        monkeypatch.setenv("CI", "1")
        argv = [str(a) for a in args]
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
        out = capsys.readouterr()
        return subprocess.CompletedProcess(argv, code, out.out, out.err)
    return _run


def _catalogue(tmp_path, files):
    folder = tmp_path / "catalogue"
    folder.mkdir()
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def _assert_nothing_ran(result, tmp_path):
    assert result.returncode == 2, result.stdout + result.stderr
    assert not (tmp_path / "run").exists()
    assert not (tmp_path / "reports").exists()


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_experiment_exits_2_naming_file_experiment_and_key(case, run_cli, tmp_path):
    edit, experiment, key = CASES[case]
    folder = _catalogue(tmp_path, {"bad.toml": edit(GOOD)})
    result = run_cli("run-suite", "--catalogue", folder, "--out", tmp_path / "run")
    _assert_nothing_ran(result, tmp_path)
    assert "bad.toml" in result.stderr
    assert experiment in result.stderr
    assert key in result.stderr


def test_duplicate_id_names_both_files(run_cli, tmp_path):
    folder = _catalogue(tmp_path, {"a.toml": GOOD, "b.toml": GOOD})
    result = run_cli("run-suite", "--catalogue", folder, "--out", tmp_path / "run")
    _assert_nothing_ran(result, tmp_path)
    assert "duplicate id" in result.stderr and "a.toml" in result.stderr
    assert "b.toml" in result.stderr and ID in result.stderr and "'id'" in result.stderr


def test_empty_catalogue(run_cli, tmp_path):
    folder = _catalogue(tmp_path, {})
    result = run_cli("run-suite", "--catalogue", folder, "--out", tmp_path / "run")
    _assert_nothing_ran(result, tmp_path)
    assert "empty catalogue" in result.stderr and str(folder) in result.stderr


def test_malformed_figures_file(run_cli, tmp_path):
    from hilqual.qualify.figures import FIGURES_FILE

    bad = tmp_path / "figures.toml"
    bad.write_text(FIGURES_FILE.read_text().replace('band = { approx = 11.0, tolerance = 0.25 }',
                                                    'band = { approx = 11.0 }', 1))
    result = run_cli("run-suite", "--catalogue", DATA / "ok", "--figures", bad,
                     "--out", tmp_path / "run")
    _assert_nothing_ran(result, tmp_path)
    assert "figures.toml" in result.stderr and "S1" in result.stderr and "band" in result.stderr


@pytest.mark.parametrize("args, key", [
    (("--set", "amplifier.torque_limit"), "--set"),
    (("--set", "amplifier.torque_limit=9.75 m"), "amplifier.torque_limit"),
    (("--set", "environment.mass=3 s"), "environment"),
    (("-k", "ZZZ-nothing"), "-k"),
    (("--rig", "no-such-rig.toml"), "no-such-rig"),
    (("--baseline", "missing.json"), "--baseline"),
    (("--jobs", "0"), "--jobs"),
])
def test_bad_command_line_exits_2(args, key, run_cli, tmp_path):
    result = run_cli("run-suite", "--catalogue", DATA / "ok", "--out", tmp_path / "run", *args)
    _assert_nothing_ran(result, tmp_path)
    assert key in result.stderr


def test_run_unknown_id_exits_2(tmp_path):
    result = hilqual("run", "S9-nothing", "--out", tmp_path / "run", cwd=tmp_path)  # a process
    _assert_nothing_ran(result, tmp_path)
    assert "S9-nothing" in result.stderr


@pytest.mark.parametrize("case, hint", [("misspelt_trace_column", "did you mean 'speed_meas_a_rad_s'"),
                                        ("misspelt_metric_kind", "did you mean 'chirp'"),
                                        ("misspelt_option", "did you mean 'at_metric'")])
def test_misspelt_names_get_a_did_you_mean(case, hint, run_cli, tmp_path):
    edit, _, _ = CASES[case]
    folder = _catalogue(tmp_path, {"bad.toml": edit(GOOD)})
    result = run_cli("run-suite", "--catalogue", folder, "--out", tmp_path / "run")
    _assert_nothing_ran(result, tmp_path)
    assert hint in result.stderr
