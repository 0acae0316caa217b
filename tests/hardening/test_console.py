"""What a person reads: the summary's first lines (what ran, the gate, the approved state),
lines that fit the screen, --quiet, the default and --verbose, the stages, the paths written,
the "did you mean"s, and one meaning of --seed."""

from pathlib import Path

import pytest

OK = Path(__file__).resolve().parents[1] / "suite" / "data" / "ok"
S3 = ["run-suite", "--catalogue", str(OK), "-k", "S3", "--seeds", "1"]


@pytest.fixture
def cli(tmp_path, monkeypatch, capsys):
    from hilqual.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("CI", "1")

    def run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def test_default_output_has_stages_table_gate_and_the_paths_written(cli):
    code, out, err = cli(*S3, "--no-report", "--out", "run")
    assert code == 0
    assert "preparing gatech-2005.toml: compiling the engine and calibrating" in err
    assert "S3-speed-step-short seed 0: done" in err
    assert "S3-speed-step-short quiet re-run: done" in err  # H1's limit-cycle check reads it
    lines = out.splitlines()
    assert lines[0].startswith("ran 1 experiment selected by 'S3' of the catalogue")
    assert "at seed(s) 0 on gatech-2005 (the simulated rig of gatech-2005.toml)" in \
        " ".join(out.split())
    assert any(line.startswith("gate: PASS (exit 0): 0 required verdict(s) fail or err")
               for line in lines[:5])
    assert "figure  metric" in out and "-- S3-speed-step-short" in out
    assert "settling_time_s" in out
    assert "history: recorded in reports/history.sqlite" in out
    assert out.rstrip().endswith("written: run/results.json, run/junit.xml")


def test_quiet_prints_the_gate_and_the_paths_only(cli):
    code, out, err = cli(*S3, "--no-report", "--out", "run", "-q")
    assert code == 0 and err == ""
    assert out.splitlines() == [  # at 100 columns (tests/conftest.py)
        "gate: PASS (exit 0): 0 required verdicts counted, 0 regressions, 0 traces out of their "
        "tubes;", "    results in run", "written: run/results.json, run/junit.xml"]


def test_quiet_still_prints_every_miss_with_its_reason(cli, tmp_path):
    code, out, _ = cli(*S3, "--no-report", "--out", "run", "-q", "--set",
                       "amplifier.torque_limit=0.5 N*m")
    assert code == 1
    assert any(line.startswith("REQUIRED ") and ": " in line for line in out.splitlines())
    assert "gate: FAIL (exit 1)" in out


def test_verbose_adds_each_stage_time(cli):
    code, _, err = cli(*S3, "--no-report", "--out", "run", "-v")
    assert code == 0 and "gatech-2005.toml ready (" in err


def test_the_report_paths_and_its_stage_are_printed(cli, tmp_path):
    code, out, err = cli(*S3, "--out", "run")
    assert code == 0
    assert "rendering run/report.html and report.pdf" in err and "reports rendered (" in err
    assert out.rstrip().endswith("written: run/results.json, run/junit.xml, run/report.html, "
                                 "run/report.pdf")
    assert (tmp_path / "run" / "report.pdf").is_file()


def test_seed_is_added_to_the_experiments_own_seed(cli, tmp_path):
    import json

    code, _, _ = cli(*S3[:-2], "--seed", "4", "--no-report", "--out", "run", "-q")
    assert code == 0
    document = json.loads((tmp_path / "run" / "results.json").read_text())
    assert document["seeds"] == [4]  # the seed of every stored trace: seeds[0]


def test_sweep_seed_is_added_to_the_specs_seed(tmp_path):
    from hilqual.sweep.spec import load_sweep_spec

    spec = tmp_path / "s.toml"
    spec.write_text('experiment = "S3-speed-step"\nseed = 3\n')
    assert load_sweep_spec(spec).seed == 3
    added = load_sweep_spec(spec, seed=2)
    assert (added.seed, added.seed_offset) == (5, 2)


def test_history_says_which_metric_names_exist(cli):
    assert cli(*S3, "--no-report", "--out", "run", "-q")[0] == 0
    code, out, _ = cli("history", "--metric", "setling")
    assert code == 0
    assert "no metric matches --metric 'setling' (did you mean 'settling_time_s'?)" in out
    code, out, _ = cli("history", "--metric", "settling")  # a substring matches, as -k
    assert "settling_time_s = " in out


def test_unknown_command_gets_a_did_you_mean(cli):
    code, _, err = cli("run-suit")
    assert code == 2 and "did you mean 'run-suite'" in err


FULL = ["run-suite", "--catalogue", str(OK), "--seeds", "1", "--no-report"]


def test_the_first_lines_say_the_run_is_the_approved_state(cli, tmp_path, monkeypatch):
    import hilqual.suite.approve

    assert cli(*FULL, "--out", "first", "-q")[0] == 0
    assert cli("approve", "first", "--approved", "approved")[0] == 0
    monkeypatch.setattr(hilqual.suite.approve, "APPROVED_DIR", tmp_path / "approved")
    code, out, _ = cli(*FULL, "--out", "again")
    head = "".join("\n".join(out.splitlines()[:9]).split())  # a long path may wrap at a /
    assert code == 0
    assert "".join(f"approved state: every verdict matches {tmp_path / 'approved'}/gatech-2005.json:"
                   " this run is the approved state".split()) in head
    code, out, _ = cli(*FULL, "--out", "changed", "--set", "amplifier.torque_limit=0.5 N*m")
    head = " ".join("\n".join(out.splitlines()[:8]).split())
    assert code == 1 and "approved state: DIFFERENT from" in head
    assert "`hilqual approve changed --check` lists them" in head


def test_a_partial_run_is_not_compared_and_says_so(cli):
    code, out, _ = cli(*S3, "--no-report", "--out", "run")
    assert code == 0
    assert "(a partial run)" in " ".join(out.split()) and "approved state" not in out


@pytest.mark.parametrize("columns", ["100", "60"])
def test_every_line_of_the_summary_fits_the_screen(cli, monkeypatch, columns):
    monkeypatch.setenv("COLUMNS", columns)
    code, out, _ = cli(*FULL, "--out", "run", "--set", "amplifier.torque_limit=0.5 N*m")
    assert code == 1
    assert "reason: saturated: torque_cmd_a_nm" in out  # a long reason, wrapped
    assert max(map(len, out.splitlines())) <= int(columns), max(out.splitlines(), key=len)


@pytest.mark.parametrize("command", ["identify", "envelope"])
def test_long_commands_take_quiet_and_verbose(command, capsys):
    from hilqual.cli import main

    with pytest.raises(SystemExit):
        main([command, "--help"])
    help_text = capsys.readouterr().out
    assert "-q, --quiet" in help_text and "-v, --verbose" in help_text


def test_identify_progress_counts_against_the_budget_with_the_time_left():
    import time

    from hilqual.cli.progress import evaluations_text

    describe = evaluations_text(200, time.monotonic() - 20.0)  # 20 s for 40 computed
    text = describe(40, 10)
    assert text.startswith("50/200 evaluations of the search's budget at most (40 computed, "
                           "10 reused; about ")
    assert "left at most" in text
    seconds = float(text.split("about ")[1].split(" s")[0])
    assert 70 <= seconds <= 80  # 150 more at 0.5 s each
    assert "budget of 200 is spent" in describe(190, 15)


def test_a_sweep_says_it_is_no_gate_when_a_requirement_may_fail(capsys, tmp_path):
    from types import SimpleNamespace

    from hilqual.cli.sweep import _print_summary

    criteria = [{"name": "K3-bandwidth", "kind": "requirement", "probability": 0.0,
                 "ci": [0.0, 0.6]},
                {"name": "S3-settling", "kind": "fidelity", "probability": 0.5, "ci": [0.1, 0.9]}]
    run = SimpleNamespace(summary={"experiment": "S1-speed-chirp", "samples": {"done": 4},
                                   "criteria": criteria, "sensitivity": {}},
                          total=4, computed=4, skipped=0, errors=0, wall_s=1.0,
                          executor="inline", out=tmp_path)
    _print_summary(run)
    out = capsys.readouterr().out
    assert "not a gate: exit 0 although K3-bandwidth (requirement) may fail" in out
    assert "S3-settling (requirement)" not in out
