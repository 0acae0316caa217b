"""End to end: a malformed FMU, FMU-rig file or trace folder given to
``hilqual run-suite --rig`` exits 2 naming the file and the problem, and writes nothing (no
run folder, no history)."""

import zipfile

import pytest

from cli_runs import copy_catalogue, hilqual_cli, listing
from fake_fmus import CONTRACT_VARIABLES, write_fake_fmu
from hilqual.cli import main


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory, experiments_dir):
    return copy_catalogue(experiments_dir, tmp_path_factory.mktemp("bad_rig_catalogue"),
                          ["S3-speed-step"])


def _missing_variable(folder):
    no_ref_b = [v for v in CONTRACT_VARIABLES if v[0] != "ref_b"]
    path = str(write_fake_fmu(folder / "model.fmu", variables=no_ref_b).resolve())
    return path, path


def _not_a_zip(folder):
    path = folder / "model.fmu"
    path.write_bytes(b"hello")
    return str(path), str(path.resolve())


def _no_model_description(folder):
    path = folder / "model.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("readme.txt", "no model here")
    return str(path), str(path.resolve())


def _fmi_1(folder):
    path = write_fake_fmu(folder / "model.fmu", version="1.0")
    return str(path), str(path.resolve())


def _rig_file_naming_no_variable(folder):
    fmu = write_fake_fmu(folder / "model.fmu")
    path = folder / "rig.toml"
    path.write_text(f'[fmu]\nfile = "{fmu}"\n[fmu.outputs]\npressure_a_pa = {{ variable = "nope" }}\n',
                    encoding="utf-8")
    return str(path), str(path)


def _absent_folder(folder):
    return f"traces:{folder / 'absent'}", str(folder / "absent")


def _no_recordings(folder):
    (folder / "recorded").mkdir()
    (folder / "recorded" / "S3-speed-step.stimulus.csv").write_text("time_s\n0\n")
    return f"traces:{folder / 'recorded'}", str(folder / "recorded")


def _bad_manifest(folder):
    (folder / "recorded").mkdir()
    (folder / "recorded" / "S3-speed-step.csv").write_text("time_s\n0\n")
    (folder / "recorded" / "manifest.json").write_text("{not json")
    return f"traces:{folder / 'recorded'}", str(folder / "recorded" / "manifest.json")


@pytest.mark.parametrize("make, problem", [
    (_missing_variable, "missing required input variable 'ref_b'"),
    (_not_a_zip, "not a zip archive"),
    (_no_model_description, "no modelDescription.xml"),
    (_fmi_1, "FMI version 1.0 is not supported"),
    (_rig_file_naming_no_variable, "no output variable 'nope'"),
    (_absent_folder, "no such trace folder"),
    (_no_recordings, "no recordings in the trace folder"),
    (_bad_manifest, "cannot read the manifest"),
], ids=lambda v: getattr(v, "__name__", None))
def test_exit_2_naming_the_problem_and_nothing_written(tmp_path, monkeypatch, capsys, catalogue,
                                                       make, problem):
    """Each case: the --rig value, and the file the message must name."""
    spec, named = make(tmp_path)
    before = listing(tmp_path)
    monkeypatch.chdir(tmp_path)  # the default run folder and history are under reports/
    code = main(["run-suite", "--rig", spec, "--catalogue", str(catalogue), "--no-report",
                 "--seeds", "1"])
    err = capsys.readouterr().err
    assert code == 2
    assert problem in err and named in err, err
    assert listing(tmp_path) == before  # no reports/<run_id>/, no reports/history.sqlite


def test_empty_traces_spec(tmp_path, monkeypatch, capsys, catalogue):
    monkeypatch.chdir(tmp_path)
    assert main(["run-suite", "--rig", "traces:", "--catalogue", str(catalogue), "--out",
                 str(tmp_path / "run")]) == 2
    assert "traces: needs a folder" in capsys.readouterr().err
    assert listing(tmp_path) == set()


def test_the_process_exits_2(tmp_path, catalogue):
    """The console command's own exit status, and an --out folder that is never made."""
    fmu, _ = _fmi_1(tmp_path)
    done = hilqual_cli("run-suite", "--rig", fmu, "--catalogue", catalogue, "--out",
                       tmp_path / "run", "--no-report", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.startswith(f"hilqual: error: {fmu}") and "FMI version 1.0" in done.stderr
    assert listing(tmp_path) == {"model.fmu"}
