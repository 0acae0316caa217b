"""``hilqual size`` end to end: the table, the JSON document, the plot, the exit codes."""

import json
import math

import numpy as np
import pytest

from hilqual.cli import main
from hilqual.units import convert

THESIS = ["--q-max", "7.5 gpm", "--p-max", "1700 psi", "--qdot-max", "20 gpm/s"]
FITS = ["--q-max", "2 gpm", "--p-max", "1000 psi", "--qdot-max", "5 gpm/s"]


def run_json(capsys, argv):
    code = main(["size", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_table_for_given_values(capsys):
    code = main(["size", *THESIS])
    out = capsys.readouterr().out
    assert code == 1  # at 20 GPM/s neither servo motor has the torque (27.9 > 19.5 N·m)
    assert "q_max     7.5 GPM" in out and "p_max     1700 psi" in out
    assert "1FT6102-8AF71  SNM2-95" in out and "27.9 / 19.5" in out
    assert "2987 / 3000" in out  # 7.5 GPM on 0.58 in³/rev: about 2990 rpm
    assert "torque: needs 27.9 N·m" in out


def test_json_document_shape_and_values(capsys):
    code, doc = run_json(capsys, THESIS)
    assert code == 1 and doc["verdict"] == "fail"
    assert set(doc) == {"schema", "source", "inputs", "required_bandwidth_hz", "optima",
                        "combinations", "verdict"}
    assert doc["source"]["kind"] == "given" and doc["source"]["rig"] == "gatech-2005"
    np.testing.assert_allclose(doc["inputs"]["p_max_pa"], convert(1700, "psi", "Pa"), rtol=1e-12)
    assert doc["inputs"]["natural_frequency_hz"] is None
    assert doc["inputs"]["loop_bandwidth_hz"] == 11.0  # figures.toml S1
    combos = {(c["servo_motor"], c["gear_motor"]): c for c in doc["combinations"]}
    assert set(combos) == {("1FT6102-8AF71", "SNM2-95"), ("1FT7044-AK7", "SNM2-95")}
    thesis = combos["1FT6102-8AF71", "SNM2-95"]
    np.testing.assert_allclose(thesis["torque_from_pressure_nm"], 17.73, atol=0.005)
    np.testing.assert_allclose(thesis["speed_required_rad_s"] * 60 / (2 * math.pi), 2987, atol=1)
    np.testing.assert_allclose(thesis["inertia_kg_m2"], 0.01198, rtol=1e-3)
    assert thesis["gear_inertia_from"] == "datasheet"
    assert thesis["checks"] == {"torque": False, "speed": True, "pressure": None,
                                "bandwidth": False}
    assert thesis["verdict"] == "fail" and thesis["torque_peak_along_run_nm"] is None
    assert [o["servo_motor"] for o in doc["optima"]] == ["1FT6102-8AF71", "1FT7044-AK7"]
    json.dumps(doc, allow_nan=False)  # no inf or nan in the document


def test_a_fitting_environment_exits_0(capsys):
    code, doc = run_json(capsys, FITS)
    assert code == 0 and doc["verdict"] == "pass"
    thesis = doc["combinations"][0]
    assert thesis["verdict"] == "pass" and thesis["torque_required_nm"] < 19.5
    # a full 2 GPM sine while holding 1000 psi: the torque limits it to 1.4 Hz, above the
    # 0.40 Hz that 5 GPM/s asks and below the 11 Hz loop
    np.testing.assert_allclose(thesis["bandwidth_required_hz"], 5 / (2 * math.pi * 2), rtol=1e-12)
    assert thesis["bandwidth_available_hz"] == thesis["bandwidth_torque_limited_hz"] < 11.0


def test_natural_frequency_above_the_loop_fails_the_bandwidth(capsys):
    """K3: an environment ringing at 12 Hz is beyond the thesis rig's 11 Hz speed loop."""
    code, doc = run_json(capsys, [*FITS, "--natural-frequency", "12 Hz"])
    assert code == 1 and doc["required_bandwidth_hz"] == 12.0
    assert doc["combinations"][0]["checks"]["bandwidth"] is False
    code, doc = run_json(capsys, [*FITS, "--natural-frequency", "12 Hz", "--loop-bandwidth", "80 Hz"])
    assert code == 0


def test_plot_png_and_svg(tmp_path, capsys):
    for name in ("size.png", "size.svg"):
        path = tmp_path / name
        main(["size", *THESIS, "--plot", str(path)])
        assert path.stat().st_size > 1000
    assert (tmp_path / "size.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "size.svg").read_bytes()[:500]
    assert not list(tmp_path.glob(".*partial"))


def test_experiment_from_the_catalogue(capsys):
    """C3's cylinder under its valve command, ideal actuator: peaks with their times, the
    oil-column frequency, and what the run asks at once per combination."""
    code, doc = run_json(capsys, ["--experiment", "C3-pressure-to-flow-30000lb"])
    assert code in (0, 1)
    source = doc["source"]
    assert source["kind"] == "experiment" and source["experiment"] == "C3-pressure-to-flow-30000lb"
    assert source["environment"] == "infinite_cylinder_pressure_to_flow"
    assert set(source["peaks"]) == {"q_max", "p_max", "qdot_max"}
    assert 0.0 < doc["inputs"]["q_max_m3_s"] < convert(6.0, "gpm", "m^3/s")  # supply: 6 GPM
    assert 1.0 < doc["inputs"]["natural_frequency_hz"] < 5.0  # 2.1 Hz (feasibility)
    for c in doc["combinations"]:
        assert 0.0 < c["torque_peak_along_run_nm"] <= c["torque_required_nm"]
    code, windowed = run_json(capsys, ["--experiment", "C3-pressure-to-flow-30000lb",
                                       "--window", "3", "10"])
    assert windowed["source"]["window_s"] == [3.0, 10.0]
    assert windowed["inputs"]["p_max_pa"] < doc["inputs"]["p_max_pa"]  # the start's spike is out


def test_experiment_with_set(capsys):
    """--set reaches the environment: a lighter boom rings faster (B6)."""
    base = ["--experiment", "B6-boom-stop-inertia", "--window", "3", "7"]
    _, heavy = run_json(capsys, base)
    _, light = run_json(capsys, [*base, "--set", "environment.inertia=250 kg*m^2"])
    ratio = light["inputs"]["natural_frequency_hz"] / heavy["inputs"]["natural_frequency_hz"]
    # √(1000/250) = 2 at equal moment arms; the lighter boom stops at a slightly other angle,
    # and the frequency is taken at the window's largest arm: 0.2 % apart
    np.testing.assert_allclose(ratio, 2.0, rtol=0.01)


@pytest.mark.parametrize(("argv", "key", "words"), [
    ([], "--q-max", "no environment to size"),
    (["--q-max", "-7.5 gpm", "--p-max", "1700 psi", "--qdot-max", "1 gpm/s"], "--q-max", "positive"),
    (["--q-max", "7.5 gpm", "--p-max", "1700 gpm", "--qdot-max", "1 gpm/s"], "--p-max", "dimension"),
    (["--q-max", "7.5 gpm", "--p-max", "1700", "--qdot-max", "1 gpm/s"], "--p-max", "missing unit"),
    (["--q-max", "7.5 gpm", "--p-max", "1700 psi"], "--qdot-max", "missing"),
    (["--q-max", "7.5 gpm", "--p-max", "1700 psi", "--qdot-max", "-1 gpm/s"], "--qdot-max",
     "negative"),
    ([*THESIS, "--natural-frequency", "4 psi"], "--natural-frequency", "dimension"),
    ([*THESIS, "--plot", "size.pdf"], "--plot", ".png or .svg"),
    ([*THESIS, "--window", "1", "2"], "--window", "only with --experiment"),
    (["--experiment", "Z9-no-such"], "--experiment", "unknown experiment"),
    (["--experiment", "S1-speed-chirp"], "--experiment", "no [environment]"),
    (["--experiment", "C3-pressure-to-flow-30000lb", "--q-max", "1 gpm"], "--experiment",
     "not both"),
    (["--experiment", "C3-pressure-to-flow-30000lb", "--window", "5", "50"], "--window",
     "duration"),
])
def test_bad_input_exits_2_naming_the_key(capsys, tmp_path, argv, key, words):
    code = main(["size", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert f"key '{key}'" in err and words in err


def test_malformed_actuator_file_exits_2_naming_file_and_key(capsys, tmp_path):
    bad = tmp_path / "gear.toml"
    bad.write_text('[[gear_motor]]\nid = "g"\nname = "g"\nsource = "s"\n'
                   'displacement = { value = "0.58 in^3/rev", source = "s" }\n'
                   'max_pressure = { value = "250 N*m", source = "s" }\n')
    plot = tmp_path / "size.png"
    code = main(["size", *THESIS, "--gear-motors", str(bad), "--plot", str(plot)])
    err = capsys.readouterr().err
    assert code == 2
    assert str(bad) in err and "gear_motor[0].max_pressure" in err and "dimension" in err
    assert not plot.exists()  # nothing written


def test_unknown_environment_parameter_via_set(capsys):
    code = main(["size", "--experiment", "C3-pressure-to-flow-30000lb",
                 "--set", "environment.colour=2 m"])
    err = capsys.readouterr().err
    assert code == 2 and "colour" in err
