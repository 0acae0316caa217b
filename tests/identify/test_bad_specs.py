"""Bad identification specs exit 2 naming the problem, and nothing is written."""

from __future__ import annotations

import pytest

from hilqual.cli import main
from hilqual.errors import InputError
from hilqual.identify import load_identify_spec, prepare_identification

from identify_helpers import spec_text


def _run(spec, tmp_path, capsys) -> tuple[int, str]:
    out = tmp_path / "out"
    code = main(["identify", str(spec), "--out", str(out)])
    assert not out.exists(), "nothing may be written for a bad spec"
    return code, capsys.readouterr().err


@pytest.mark.parametrize("change, problem", [
    (('"rig.gear_motor.viscous_friction" = {}', '"rig.hose.colour" = {}'),
     "parameters.rig.hose.colour.*unknown parameter"),
    (('"rig.gear_motor.viscous_friction" = {}', '"rig.motor.rotor_inertia" = {}'),
     "rig.motor.rotor_inertia.*not declared uncertain"),
    (('"rig.gear_motor.viscous_friction" = {}',
      '"rig.gear_motor.viscous_friction" = { low = "1e-5 N*m*s/rad" }'),
     "bounds outside the declared range"),
    (('held_out = ["S4"]', 'held_out = ["S4", "S3"]'),
     "key 'held_out'.*held-out figure 'S3' is also a training figure"),
    (("budget = 12", "budget = 0"), "key 'budget'.*zero budget"),
    (("budget = 12", "budget = 3"), "key 'budget'.*below one generation"),
    (('training = ["S3"]', 'training = ["S9"]'), "training\\[0\\].*'S9' is not in"),
    (("seed = 1", "seed = 1\nbudgett = 3"), "budgett.*unknown key"),
    (('held_out_seeds = [0]', 'held_out_seeds = [0, 0]'), "held_out_seeds.*repeat"),
])
def test_bad_spec_exits_2_naming_the_problem(s3_figures, write_spec, tmp_path, capsys, change,
                                             problem):
    text = spec_text(s3_figures)
    assert change[0] in text
    code, err = _run(write_spec(text.replace(change[0], change[1])), tmp_path, capsys)
    assert code == 2
    assert "spec.toml" in err
    assert __import__("re").search(problem, err), err


def test_a_figure_no_experiment_carries(s3_figures, write_spec, tmp_path, capsys):
    """R8 (torque share at 1700 psi, 2.1 GPM) has no experiment in the catalogue."""
    text = spec_text(s3_figures).replace('training = ["S3"]', 'training = ["S3", "R8"]')
    text = "\n".join(line for line in text.splitlines() if not line.startswith("figures"))
    code, err = _run(write_spec(text), tmp_path, capsys)
    assert code == 2 and "training[1]" in err and "no experiment of the catalogue" in err


def test_missing_spec_file_and_missing_arguments(tmp_path, capsys):
    assert main(["identify", str(tmp_path / "none.toml")]) == 2
    assert "no such identification spec file" in capsys.readouterr().err
    assert main(["identify"]) == 2
    assert "SPEC" in capsys.readouterr().err
    assert main(["identify", "--figures-from", str(tmp_path / "r.json")]) == 2
    assert "--figures-out" in capsys.readouterr().err


def test_unreachable_scheduler_writes_nothing(s3_figures, write_spec, tmp_path, capsys):
    spec = write_spec(spec_text(s3_figures))
    out = tmp_path / "out"
    code = main(["identify", str(spec), "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"])
    assert code == 2 and not out.exists()
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def test_prepare_validates_without_writing(s3_figures, write_spec):
    spec = load_identify_spec(write_spec(spec_text(s3_figures)))
    prepared = prepare_identification(spec)
    assert [e.id for e in prepared.training_experiments] == ["S3-speed-step"]
    assert prepared.held_out_experiments == ()           # S4 is on the training record
    assert prepared.batch == 6                           # CMA-ES: 4 + floor(3 ln 2)
    assert [p.key for p in prepared.parameters] == ["rig.amplifier.torque_time_constant",
                                                     "rig.gear_motor.viscous_friction"]


def test_the_fingerprint_ignores_budget_seed_and_held_out(s3_figures, write_spec):
    base = prepare_identification(load_identify_spec(write_spec(spec_text(s3_figures))))
    other = spec_text(s3_figures, budget=30).replace("seed = 1", "seed = 7") \
        .replace('held_out = ["S4"]', 'held_out = ["R5"]')
    changed = prepare_identification(load_identify_spec(write_spec(other, "other.toml")))
    assert changed.context.fingerprint == base.context.fingerprint
    narrower = spec_text(s3_figures).replace('"rig.gear_motor.viscous_friction" = {}',
                                             '"rig.gear_motor.viscous_friction" = { high = "1e-3 N*m*s/rad" }')
    moved = prepare_identification(load_identify_spec(write_spec(narrower, "narrow.toml")))
    assert moved.context.fingerprint != base.context.fingerprint


def test_h1_alone_is_no_training(s3_figures, write_spec):
    text = spec_text(s3_figures).replace('training = ["S3"]', 'training = ["H1"]')
    with pytest.raises(InputError, match="H1 alone"):
        load_identify_spec(write_spec(text))
