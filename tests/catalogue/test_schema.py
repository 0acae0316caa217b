"""Experiment schema and loader: valid examples load; malformed entries fail clearly.

Every malformed case asserts that the CatalogueError names the file, the experiment id and
the key (the command line then exits 2 with a message naming the file, the key and the problem).
"""

from pathlib import Path

import numpy as np
import pytest

from hilqual.catalogue.loader import (
    apply_overrides,
    load_catalogue,
    load_experiment,
    resolve_criteria,
    sweep_points,
)
from hilqual.catalogue.schema import PressurePort, SpeedPort
from hilqual.errors import CatalogueError, InputError
from hilqual.qualify.criteria import AtMost
from hilqual.qualify.figures import load_figures
from hilqual.units import psi_to_pa

DATA = Path(__file__).parent / "data"
RIGS = DATA / "rigs"
EXAMPLES = DATA / "experiments"

BASE = '''
id = "S3-speed-step"
title = "Speed step"
figures = ["S3"]
rig = "gatech-2005"
duration = "2 s"

[ports.a]
mode = "speed"
reference = { kind = "step", initial = "0.05 normalized", final = "0.1 normalized", at = "0.5 s" }

[ports.b]
mode = "pressure"
reference = { kind = "hold", value = "100 psi" }

[[metrics]]
name = "settling_time_s"
kind = "step"
input = "ref_speed_a_rad_s"
output = "speed_meas_a_rad_s"
window = ["0.5 s", "1.5 s"]
options = { t_step = "0.5 s" }

[[criteria]]
figure = "S3"
metric = "settling_time_s"
'''


@pytest.fixture(scope="module")
def figures():
    return load_figures()


def write(tmp_path, text, name="exp.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def load(path, figures):
    return load_experiment(path, figures=figures, rigs_dir=RIGS)


class TestValid:
    def test_base_loads_into_si(self, tmp_path, figures):
        exp = load(write(tmp_path, BASE), figures)
        assert isinstance(exp.ports.a, SpeedPort) and isinstance(exp.ports.b, PressurePort)
        np.testing.assert_allclose(exp.ports.b.reference.value, psi_to_pa(100.0))
        np.testing.assert_allclose(exp.ports.a.reference.final, 0.1 * 100 * np.pi)
        assert exp.duration == 2.0
        assert exp.valve.command.sample([0.0])[0] == 6.0  # default: neutral valve
        assert exp.source == tmp_path / "exp.toml" and exp.rig_path == RIGS / "gatech-2005.toml"

    def test_example_catalogue(self, figures):
        catalogue = load_catalogue(EXAMPLES, figures=figures, rigs_dir=RIGS)
        assert catalogue.ids() == ("B6-boom-stop-inertia", "C3-cylinder-pressure-to-flow",
                                   "S1-speed-chirp")
        assert [e.id for e in catalogue.select("S1")] == ["S1-speed-chirp"]
        assert [e.id for e in catalogue.select("C*")] == ["C3-cylinder-pressure-to-flow"]

    def test_wording_kept(self, figures):
        exp = load(EXAMPLES / "s1_speed_chirp.toml", figures)
        assert exp.ports.a.reference.wording.startswith('{kind = "chirp", offset = "0.1 normalized"')

    def test_narrowed_band_replaces_figure_band(self, figures):
        exp = load(EXAMPLES / "c3_pressure_to_flow.toml", figures)
        bands = {c.metric: c.band for c in resolve_criteria(exp, figures)}
        assert bands["torque_noise_share_pct"] == AtMost(4.0)

    def test_sweep_points_and_overrides(self, figures):
        exp = load(EXAMPLES / "b6_boom_stop_inertia.toml", figures)
        points = sweep_points(exp)
        assert [p["environment.inertia"] for p in points] == [
            "1000 kg*m^2", "250 kg*m^2", "200 kg*m^2", "100 kg*m^2"]
        again = load_experiment(exp.source, figures=figures, rigs_dir=RIGS, overrides=points[3])
        assert again.environment.quantity("inertia", "kg*m^2") == 100.0
        # three B6 checks on frequency_hz: the trend and two sweep points
        assert len(resolve_criteria(exp, figures)) == 3

    def test_overrides_skip_rig_keys_and_copy(self):
        data = {"environment": {"mass": "1 lb"}}
        out = apply_overrides(data, {"environment.mass": "2 lb", "rig.motor.inertia": "1 kg*m^2"})
        assert out == {"environment": {"mass": "2 lb"}} and data["environment"]["mass"] == "1 lb"

    def test_bench_reaches_the_scenario(self, tmp_path, figures):
        """A [bench] (thesis Fig. 12) replaces the valve on its port in the rig's Scenario."""
        from hilqual.catalogue.scenario import build_scenario
        from hilqual.rig import load_rig

        text = BASE.replace("[[metrics]]", '[setup]\nsupply = "off"\n\n[bench]\nport = "b"\n'
                            'flow = "3.5 gpm"\nsupply_pressure = "1000 psi"\n\n[[metrics]]', 1)
        exp = load(write(tmp_path, text), figures)
        scenario = build_scenario(exp, load_rig())
        np.testing.assert_allclose(scenario.bench_flow_b, 3.5 * 6.30901964e-5, rtol=1e-6)
        np.testing.assert_allclose(scenario.bench_supply_pressure_b, psi_to_pa(1000.0))
        assert scenario.bench_flow_a is None and scenario.supply == "off"
        assert not scenario.bench_regulated_b
        regulated = load(write(tmp_path, text.replace('supply_pressure = "1000 psi"',
                                                      'supply_pressure = "1000 psi"\nregulated = true')), figures)
        assert build_scenario(regulated, load_rig()).bench_regulated_b

    def test_regulated_bench_needs_its_supply(self, tmp_path, figures):
        text = BASE.replace("[[metrics]]", '[setup]\nsupply = "off"\n\n[bench]\nport = "b"\n'
                            'flow = "3.5 gpm"\nregulated = true\n\n[[metrics]]', 1)
        with pytest.raises(CatalogueError, match="bench.regulated"):
            load(write(tmp_path, text), figures)

    def test_rig_as_path(self, tmp_path, figures):
        rig = write(tmp_path, 'name = "mine"\n', "my_rig.toml")
        exp = load(write(tmp_path, BASE.replace('rig = "gatech-2005"', 'rig = "my_rig.toml"')),
                   figures)
        assert exp.rig_path == rig


# (name, replace-this, with-this, key expected in the message, words expected)
MALFORMED = [
    ("unknown key", 'duration = "2 s"', 'duration = "2 s"\ncolour = "red"', "colour",
     "unknown key"),
    ("unknown signal key", 'at = "0.5 s" }', 'at = "0.5 s", slope = 2 }',
     "ports.a.reference.slope", "unknown key"),
    ("missing unit", 'duration = "2 s"', 'duration = "2"', "duration", "missing unit"),
    ("wrong dimension", 'value = "100 psi"', 'value = "100 gpm"', "ports.b.reference.value",
     "dimension"),
    ("negative duration", 'duration = "2 s"', 'duration = "-2 s"', "duration", "positive"),
    ("negative time", 'at = "0.5 s"', 'at = "-0.5 s"', "ports.a.reference.at", "negative"),
    ("chirp above Nyquist",
     'reference = { kind = "step", initial = "0.05 normalized", final = "0.1 normalized", at = "0.5 s" }',
     'reference = { kind = "chirp", offset = "0.1 normalized", amplitude = "0.03 normalized", '
     'f0 = "0.5 Hz", f1 = "700 Hz", start = "0.1 s", stop = "1.9 s" }',
     "ports.a.reference.f1", "Nyquist"),
    ("missing figure", 'figures = ["S3"]', 'figures = ["S3", "X9"]', "figures[1]", "X9"),
    ("unknown rig", 'rig = "gatech-2005"', 'rig = "no-such-rig"', "rig", "unknown rig"),
    ("criterion metric not defined", 'metric = "settling_time_s"\n',
     'metric = "overshoot_pct"\n', "criteria[0].metric", "not defined"),
    ("port mode without reference",
     'mode = "pressure"\nreference = { kind = "hold", value = "100 psi" }', 'mode = "pressure"',
     "ports.b.reference", "missing required key"),
    ("valve command out of range", "[[metrics]]",
     '[valve]\ncommand = { kind = "sequence", points = [["0 s", 6.0], ["1 s", 9.5]] }\n\n[[metrics]]',
     "valve.command", "outside the allowed range 3…9"),
    ("signal after the end", 'at = "0.5 s"', 'at = "5 s"', "ports.a.reference",
     "after the end"),
    ("band widened", 'metric = "settling_time_s"\n',
     'metric = "settling_time_s"\nband = { at_most = 1.0 }\n', "criteria[0].band", "never widen"),
    ("figure without that check", '[[criteria]]\nfigure = "S3"\nmetric = "settling_time_s"\n',
     '[[metrics]]\nname = "overshoot_pct"\nkind = "step"\noutput = "speed_meas_a_rad_s"\n'
     'options = { t_step = "0.5 s" }\n\n[[criteria]]\nfigure = "S3"\nmetric = "overshoot_pct"\n', "criteria[0].metric", "no check"),
    ("environment mode without table", 'mode = "pressure"\nreference = { kind = "hold", value = "100 psi" }',
     'mode = "environment"', "ports.b.mode", "[environment]"),
    ("sweep key not in the file", "[[criteria]]",
     '[sweep]\n"environment.mass" = ["1 lb"]\n\n[[criteria]]', "sweep.environment.mass",
     "names no value"),
    ("id without its figure", 'figures = ["S3"]', 'figures = ["S1"]', "id", "begins with"),
    ("bad port mode", 'mode = "pressure"', 'mode = "torque"', "ports.b", "mode = speed"),
    ("metric name without unit suffix", 'name = "settling_time_s"', 'name = "settling"',
     "metrics[0].name", "unit suffix"),
    ("bench without supply off", "[[metrics]]",
     '[bench]\nport = "b"\nflow = "3 gpm"\nsupply_pressure = "1000 psi"\n\n[[metrics]]',
     "setup.supply", 'supply = "off"'),
    ("bench flow not positive", "[[metrics]]",
     '[setup]\nsupply = "off"\n\n[bench]\nport = "b"\nflow = "0 gpm"\n\n[[metrics]]',
     "bench.flow", "must be positive"),
    ("bench supply of the wrong dimension", "[[metrics]]",
     '[setup]\nsupply = "off"\n\n[bench]\nport = "b"\nflow = "3 gpm"\nsupply_pressure = "1000 gpm"\n\n[[metrics]]',
     "bench.supply_pressure", "dimension"),
    ("bench unknown key", "[[metrics]]",
     '[setup]\nsupply = "off"\n\n[bench]\nport = "b"\nflow = "3 gpm"\nopening = 0.5\n\n[[metrics]]',
     "bench.opening", "unknown key"),
]


@pytest.mark.parametrize("name,old,new,key,words", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_entry(tmp_path, figures, name, old, new, key, words):
    assert old in BASE, name
    path = write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(CatalogueError) as info:
        load(path, figures)
    message = str(info.value)
    assert str(path) in message
    assert "'S3-speed-step'" in message
    assert f"key '{key}'" in message
    assert words in message
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)


def test_parse_errors_show_an_example(tmp_path, figures):
    path = write(tmp_path, BASE.replace('value = "100 psi"', 'value = "100"'))
    with pytest.raises(CatalogueError, match=r"Example of a valid entry: \{kind = \"hold\""):
        load(path, figures)


def test_toml_syntax_error_names_file_experiment_and_key(tmp_path, figures):
    path = write(tmp_path, BASE.replace('duration = "2 s"', "duration = 2 s"))
    with pytest.raises(CatalogueError) as info:
        load(path, figures)
    message = str(info.value)
    assert str(path) in message and "'S3-speed-step'" in message
    assert "key 'duration'" in message and "TOML syntax error" in message


def test_duplicate_id_across_files(tmp_path, figures):
    write(tmp_path, BASE, "a.toml")
    write(tmp_path, BASE, "b.toml")
    with pytest.raises(CatalogueError) as info:
        load_catalogue(tmp_path, figures=figures, rigs_dir=RIGS)
    message = str(info.value)
    assert "duplicate id" in message and "'S3-speed-step'" in message and "key 'id'" in message
    assert str(tmp_path / "a.toml") in message and str(tmp_path / "b.toml") in message


def test_empty_catalogue(tmp_path, figures):
    (tmp_path / "README.md").write_text("no experiments here")
    with pytest.raises(CatalogueError, match="empty catalogue") as info:
        load_catalogue(tmp_path, figures=figures, rigs_dir=RIGS)
    assert str(tmp_path) in str(info.value) and "experiment" in str(info.value)


def test_missing_catalogue_directory(tmp_path, figures):
    with pytest.raises(CatalogueError, match="does not exist"):
        load_catalogue(tmp_path / "nope", figures=figures, rigs_dir=RIGS)
