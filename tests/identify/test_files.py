"""The identified rig and environment files, and figures files made from measured results."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hilqual.cli import main
from hilqual.errors import InputError
from hilqual.identify.measured import figures_from_results
from hilqual.identify.parameters import resolve_parameters
from hilqual.identify.rigfile import (rounded_values, write_identified_environment,
                                      write_identified_rig)
from hilqual.identify.spec import parse_identify_spec
from hilqual.environments.base import REFERENCE_DIR, load_parameter_file, uncertain_parameters
from hilqual.qualify.criteria import Approx, AtLeast
from hilqual.qualify.figures import load_figures
from hilqual.rig import load_rig
from hilqual.rig.params import default_rig_path


def _parameters(keys):
    spec = parse_identify_spec({"training": ["P4"], "budget": 10,
                                "parameters": {k: {} for k in keys}}, file="spec.toml")
    return resolve_parameters(spec, load_rig())


def test_identified_rig_file_loads_with_the_new_values(tmp_path):
    parameters = _parameters(["rig.hose.bulk_modulus", "rig.valve.compensator_time_constant"])
    values = rounded_values(parameters, [7.123456789e8, 2.5e-3])
    np.testing.assert_allclose(values, [7.12346e8, 2.5e-3], rtol=1e-12)  # 6 digits
    target = write_identified_rig(default_rig_path(), tmp_path / "r.toml", parameters, values,
                                  identification="demo", training=["P4", "Z1"])
    rig = load_rig(target)
    np.testing.assert_allclose([rig["hose.bulk_modulus"], rig["valve.compensator_time_constant"]],
                               values, rtol=1e-12)
    assert rig.name == "gatech-2005-identified-demo"
    assert rig.fitted_to["hose.bulk_modulus"] == ("P4", "Z1")
    assert rig.fitted_to["valve.compensator_time_constant"] == ("P4", "Z1")  # was ["P4"]
    declared, before = rig.uncertain["hose.bulk_modulus"], load_rig().uncertain["hose.bulk_modulus"]
    assert (declared.low, declared.high, declared.scale, declared.source) == \
        (before.low, before.high, before.scale, before.source)   # the bounds kept
    assert declared.prior == values[0]   # a next identification starts from the found value
    assert "was 0.9e9 Pa" in rig.sources["hose.bulk_modulus"]
    # everything else as it was, comments included
    nominal = load_rig()
    for section, table in nominal.values.items():
        for key, value in table.items():
            if f"{section}.{key}" not in ("hose.bulk_modulus", "valve.compensator_time_constant"):
                assert rig.values[section][key] == value
    text = target.read_text(encoding="utf-8")
    assert text.startswith("# The 2005 Georgia Tech motor-pair HIL rig.")


def test_identified_environment_file_loads(tmp_path):
    parameters = _parameters(["environment.backhoe_4410.coulomb_friction"])
    target = write_identified_environment(REFERENCE_DIR / "backhoe_4410.toml", tmp_path / "b.toml",
                                          parameters, [412.5], stem="backhoe_4410",
                                          identification="demo", training=["B1"])
    values, sources = load_parameter_file(target, ("parameters",))
    assert values["coulomb_friction"] == "412.5 N" and "identified" in sources["coulomb_friction"]
    assert "coulomb_friction" in uncertain_parameters(target, ("parameters",))


def _results(tmp_path, experiments) -> str:
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"schema": 2, "run_id": "r1", "rig": {"description": "rig X"},
                                "experiments": experiments}), encoding="utf-8")
    return path


S1_ENTRY = {"id": "S1-speed-chirp", "sweep": None,
            "metrics": {"bandwidth_90deg_hz": {"value": 12.0, "per_seed": [12.0, 11.0, 13.0]},
                        "torque_share_at_bandwidth_pct": {"value": None, "per_seed": [None]}},
            "criteria": [{"figure": "S1", "metric": "bandwidth_90deg_hz"},
                         {"figure": "S2", "metric": "torque_share_at_bandwidth_pct"},
                         {"figure": "K3", "metric": "bandwidth_90deg_hz"}]}
B6_ENTRY = {"id": "B6-boom-stop-inertia",
            "sweep": {"environment.inertia": ["1000 kg*m^2", "250 kg*m^2"]},
            "metrics": {"frequency_hz": {"value": [3.0, 4.0], "per_seed": [[3.0, 4.0], [3.2, 4.4]]}},
            "criteria": [{"figure": "B6", "metric": "frequency_hz"}]}


def test_measured_bands_around_seed_averaged_values(tmp_path):
    out = figures_from_results(_results(tmp_path, [S1_ENTRY, B6_ENTRY]), tmp_path / "f.toml",
                               tolerance=0.05)
    figures = load_figures(out)
    (s1,) = figures["S1"].check
    assert isinstance(s1.band, Approx) and s1.band.tolerance == 0.05
    np.testing.assert_allclose(s1.band.value, 12.0)            # mean of 12, 11, 13
    assert "rig X" in s1.reason
    assert figures["S2"].kind == "context" and not figures["S2"].check  # NaN: not measured
    assert isinstance(figures["K3"].check[0].band, AtLeast)   # a requirement stays as written
    b6 = figures["B6"].check
    assert [c.at.value for c in b6] == ["1000 kg*m^2", "250 kg*m^2"]
    np.testing.assert_allclose([c.band.value for c in b6], [3.1, 4.2])
    assert figures["P4"].kind == "context"                     # not in the run


def test_measured_figures_command_and_its_errors(tmp_path, capsys):
    results = _results(tmp_path, [S1_ENTRY])
    out = tmp_path / "f.toml"
    assert main(["identify", "--figures-from", str(results), "--figures-out", str(out)]) == 0
    assert load_figures(out)["S1"].check[0].band.tolerance == 0.02  # the default
    assert main(["identify", "--figures-from", str(results), "--figures-out", str(out)]) == 2
    assert "exists already" in capsys.readouterr().err
    with pytest.raises(InputError, match="tolerance"):
        figures_from_results(results, tmp_path / "g.toml", tolerance=0.0)
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": 1}', encoding="utf-8")
    with pytest.raises(InputError, match="schema 3 or 2"):
        figures_from_results(bad, tmp_path / "h.toml")
    assert not (tmp_path / "g.toml").exists() and not (tmp_path / "h.toml").exists()
