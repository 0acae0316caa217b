"""``hilqual linearize`` end to end: the JSON document, the text tables, exit codes."""

import json

import pytest

from hilqual.cli import main


@pytest.fixture(scope="module")
def s1_document():
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["linearize", "S1-speed-chirp", "--json", "--samples", "2", "--window", "20 ms"])
    assert code == 0
    return json.loads(out.getvalue())


def test_json_document_has_the_issues_shape(s1_document):
    d = s1_document
    assert d["experiment"] == "S1-speed-chirp"
    assert d["at_s"] == pytest.approx(1.98)  # the tick before the chirp's start at 2 s
    assert d["modes"] and all({"frequency_hz", "damping_ratio", "states"} <= set(m) for m in d["modes"])
    assert all(isinstance(s, str) for m in d["modes"] for s in m["states"])
    assert set(d["margins"]) == {"speed_a", "speed_b"}  # supply off: no flow loop
    assert {"gain_margin_db", "phase_margin_deg", "delay_margin_s", "stable_gain_db"} <= set(d["margins"]["speed_a"])
    assert 8.0 < d["bandwidth_90deg_hz"] < 16.0  # S1: the chirp measures 12.2 Hz
    assert d["operating_point"]["stuck"] == {"a": False, "b": True}
    assert "sensitivities" not in d


def test_text_output_names_the_motor_hose_modes_and_margins(capsys):
    assert main(["linearize", "P3-pressure-step-final", "--at", "3.4 s", "--samples", "1", "--window", "0"]) == 0
    text = capsys.readouterr().out
    assert "P3-pressure-step-final at 3.400 s" in text
    assert "[motor-hose a]" in text and "pressure_a:" in text and "flow:" in text


def test_sensitivity_adds_a_ranked_list(capsys, monkeypatch):
    import hilqual.analysis.summary as summary

    calls = {}
    original = summary.sensitivities

    def few(*args, **kwargs):  # two parameters keep the test short; the ranking is tested elsewhere
        calls["keys"] = ["hose.bulk_modulus", "pressure_controller.p3_kd"]
        return original(*args, keys=calls["keys"], **kwargs)

    monkeypatch.setattr(summary, "sensitivities", few)
    assert main(["linearize", "P3-pressure-step-final", "--at", "3.4", "--samples", "2", "--window", "8 ms",
                 "--json", "--sensitivity"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert {s["parameter"] for s in document["sensitivities"]} == set(calls["keys"])
    assert all({"d_damping_d_log", "d_frequency_hz_d_log", "port", "similarity"} <= set(s)
               for s in document["sensitivities"])


@pytest.mark.parametrize("argv, message", [
    (["linearize", "NOPE"], "unknown experiment id"),
    (["linearize", "S1-speed-chirp", "--at", "abc"], "--at"),
    (["linearize", "S1-speed-chirp", "--at", "99 s"], "--at"),
    (["linearize", "S1-speed-chirp", "--at", "3 psi"], "--at"),
    (["linearize", "S1-speed-chirp", "--window", "-1 s"], "--window"),
    (["linearize", "S1-speed-chirp", "--samples", "0"], "--samples"),
    (["linearize", "S1-speed-chirp", "--set", "motor.rotor_inertia=2 psi"], "rotor_inertia"),
])
def test_bad_input_exits_2_with_the_key_named(capsys, argv, message):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_the_command_is_registered():
    from hilqual.cli import COMMANDS

    assert COMMANDS["linearize"][0] == "hilqual.cli.linearize"
    from hilqual.analysis.ensemble import SAMPLES, WINDOW_S
    from hilqual.cli.linearize import SAMPLES as CLI_SAMPLES, WINDOW_S as CLI_WINDOW_S

    assert (CLI_SAMPLES, CLI_WINDOW_S) == (SAMPLES, WINDOW_S)  # the CLI's defaults
