"""``hilqual analyze`` end to end, and reading traces from CSV and .mat."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import scipy.io
import scipy.signal

from hilqual.cli import main
from hilqual.errors import TraceError
from hilqual.traceio import read_trace

DT = 1e-3
FN, ZETA = 8.0, 0.5  # plant of the synthetic traces [Hz], [1]
PSI = 6894.757293168  # [Pa]


def _step_trace():
    """500 -> 300 psi pressure step at 1 s through a 2nd-order plant, in Pa."""
    t = np.arange(0.0, 3.0, DT)
    wn = 2 * np.pi * FN
    wd = wn * np.sqrt(1 - ZETA**2)
    tau = np.clip(t - 1.0, 0.0, None)
    r = 1 - np.exp(-ZETA * wn * tau) * (np.cos(wd * tau) + ZETA / np.sqrt(1 - ZETA**2)
                                        * np.sin(wd * tau))
    ref = np.where(t >= 1.0, 300.0, 500.0) * PSI
    return pd.DataFrame({"time_s": t, "ref_pressure_a_pa": ref,
                         "pressure_a_pa": (500.0 - 200.0 * r) * PSI})


def _chirp_trace():
    t = np.arange(0.0, 10.0, DT)
    u = scipy.signal.chirp(t, 0.5, 10.0, 50.0, phi=-90)
    wn = 2 * np.pi * FN
    plant = scipy.signal.lti([wn**2], [1.0, 2 * ZETA * wn, wn**2]).to_ss()
    disc = scipy.signal.cont2discrete((plant.A, plant.B, plant.C, plant.D), DT, method="foh")
    y = np.asarray(scipy.signal.dlsim(disc, u)[1]).ravel()
    return pd.DataFrame({"time_s": t, "ref_speed_a_rad_s": 50 * u, "speed_a_rad_s": 50 * y})


def _run_json(capsys, argv):
    code = main(argv + ["--json"])
    out = capsys.readouterr().out
    assert code == 0
    return json.loads(out)["metrics"]


@pytest.fixture
def step_csv(tmp_path):
    path = tmp_path / "step.csv"
    _step_trace().to_csv(path, index=False)
    return path


class TestAnalyzeStep:
    ARGS = ["--input", "ref_pressure_a_pa", "--output", "pressure_a_pa", "--kind", "step"]

    def test_json_metrics(self, capsys, step_csv):
        metrics = _run_json(capsys, ["analyze", str(step_csv), *self.ARGS])
        wd = 2 * np.pi * FN * np.sqrt(1 - ZETA**2)
        overshoot = 100 * np.exp(-np.pi * ZETA / np.sqrt(1 - ZETA**2))
        # sampled peak: within 0.5 wn² (DT/2)² of the exact overshoot
        np.testing.assert_allclose(metrics["overshoot_pct"]["value"], overshoot, atol=0.02)
        np.testing.assert_allclose(metrics["peak_time_s"]["value"], np.pi / wd, atol=DT)
        np.testing.assert_allclose(metrics["steady_state_error"]["value"], 0.0, atol=1e-9)
        assert metrics["settling_time_s"]["unit"] == "s"
        assert metrics["overshoot_pct"]["unit"] == "%"
        assert set(metrics) >= {"rise_time_s", "settling_time_s", "delay_s"}
        assert metrics["peak_value"]["unit"] == "Pa"  # from the column's suffix

    def test_band_option(self, capsys, step_csv):
        narrow = _run_json(capsys, ["analyze", str(step_csv), *self.ARGS, "--band", "0.02"])
        wide = _run_json(capsys, ["analyze", str(step_csv), *self.ARGS, "--band", "0.05"])
        assert wide["settling_time_s"]["value"] < narrow["settling_time_s"]["value"]

    def test_window_takes_one_step_of_a_500_300_500_record(self, capsys, step_csv, tmp_path):
        one = _step_trace()
        back = one.copy()  # the same plant back up to 500 psi at 4 s
        back["time_s"] += 3.0
        back["ref_pressure_a_pa"] = 800.0 * PSI - back["ref_pressure_a_pa"]
        back["pressure_a_pa"] = 800.0 * PSI - back["pressure_a_pa"]
        path = tmp_path / "both.csv"
        pd.concat([one, back], ignore_index=True).to_csv(path, index=False)
        alone = _run_json(capsys, ["analyze", str(step_csv), *self.ARGS])
        cut = _run_json(capsys, ["analyze", str(path), *self.ARGS, "--window", "0,2.999"])
        for name in ("overshoot_pct", "settling_time_s", "peak_time_s", "rise_time_s"):
            assert cut[name]["value"] == pytest.approx(alone[name]["value"], abs=1e-9), name
        second = _run_json(capsys, ["analyze", str(path), *self.ARGS, "--window", "3 s,6 s"])
        assert second["overshoot_pct"]["value"] == pytest.approx(alone["overshoot_pct"]["value"],
                                                                 rel=1e-6)

    @pytest.mark.parametrize("window", ["4,2", "7,8", "1"])
    def test_a_window_outside_the_record_is_an_input_error(self, capsys, step_csv, window):
        assert main(["analyze", str(step_csv), *self.ARGS, "--window", window]) == 2
        assert "--window" in capsys.readouterr().err

    def test_every_metric_nan_exits_1_saying_so(self, capsys, tmp_path):
        flat = _step_trace()
        flat["ref_pressure_a_pa"] = 500.0 * PSI
        flat["pressure_a_pa"] = 500.0 * PSI
        path = tmp_path / "flat.csv"
        flat.to_csv(path, index=False)
        code = main(["analyze", str(path), "--input", "ref_pressure_a_pa", "--output",
                     "pressure_a_pa", "--kind", "oscillation"])
        out, err = capsys.readouterr()
        assert code == 1 and "every metric" in err and "NaN" in err
        assert "nan values:" in out

    def test_a_misspelt_column_gets_a_did_you_mean(self, capsys, step_csv):
        args = [a if a != "pressure_a_pa" else "presure_a_pa" for a in self.ARGS]
        assert main(["analyze", str(step_csv), *args]) == 2
        assert "did you mean 'pressure_a_pa'?" in capsys.readouterr().err

    def test_t_step_option(self, capsys, step_csv):
        metrics = _run_json(capsys, ["analyze", str(step_csv), *self.ARGS, "--t-step", "1.0"])
        assert metrics["delay_s"]["value"] < 0.01

    def test_table(self, capsys, step_csv):
        assert main(["analyze", str(step_csv), *self.ARGS]) == 0
        out = capsys.readouterr().out
        assert "settling_time_s" in out and "overshoot_pct" in out

    def test_missing_column_exits_2_naming_it(self, capsys, step_csv):
        code = main(["analyze", str(step_csv), "--input", "ref_pressure_a_pa",
                     "--output", "pressure_b_pa", "--kind", "step"])
        assert code == 2
        err = capsys.readouterr().err
        assert "pressure_b_pa" in err and str(step_csv) in err

    def test_missing_time_column_hints_at_the_option(self, capsys, step_csv):
        code = main(["analyze", str(step_csv), *self.ARGS, "--time", "tout"])
        assert code == 2
        assert "--time" in capsys.readouterr().err

    def test_bad_band_exits_2(self, capsys, step_csv):
        assert main(["analyze", str(step_csv), *self.ARGS, "--band", "1.5"]) == 2
        assert "--band" in capsys.readouterr().err

    def test_missing_file_exits_2(self, capsys, tmp_path):
        assert main(["analyze", str(tmp_path / "none.csv"), *self.ARGS]) == 2
        assert "no such file" in capsys.readouterr().err

    def test_nan_in_used_column_exits_2(self, capsys, tmp_path):
        frame = _step_trace()
        frame.loc[1500, "pressure_a_pa"] = np.nan
        path = tmp_path / "nan.csv"
        frame.to_csv(path, index=False)
        assert main(["analyze", str(path), *self.ARGS]) == 2
        err = capsys.readouterr().err
        assert "pressure_a_pa" in err and "NaN" in err

    def test_never_settling_prints_null_with_reason(self, capsys, tmp_path):
        t = np.arange(0.0, 3.0, DT)
        frame = pd.DataFrame({"time_s": t, "u": (t >= 1.0) * 1.0,
                              "y": (t >= 1.0) * (1 - np.cos(2 * np.pi * 2 * (t - 1.0)))})
        path = tmp_path / "ringing.csv"
        frame.to_csv(path, index=False)
        metrics = _run_json(capsys, ["analyze", str(path), "--input", "u", "--output", "y",
                                     "--kind", "step"])
        assert metrics["settling_time_s"]["value"] is None
        assert "never settles" in metrics["settling_time_s"]["reason"]

    def test_subprocess(self, step_csv):
        proc = subprocess.run(
            [sys.executable, "-m", "hilqual.cli", "analyze", str(step_csv), *self.ARGS, "--json"],
            capture_output=True, text=True, timeout=120, check=False)
        assert proc.returncode == 0, proc.stderr
        assert "settling_time_s" in json.loads(proc.stdout)["metrics"]


class TestAnalyzeChirpAndOscillation:
    def test_chirp_from_a_mat_struct(self, capsys, tmp_path):
        frame = _chirp_trace()
        path = tmp_path / "chirp.mat"
        scipy.io.savemat(path, {"log": {c: frame[c].to_numpy() for c in frame.columns},
                                "Ts": DT})
        metrics = _run_json(capsys, ["analyze", str(path), "--input", "ref_speed_a_rad_s",
                                     "--output", "speed_a_rad_s", "--kind", "chirp"])
        # −90° at wn exactly for a 2nd-order plant (2 % as in the metric tests)
        np.testing.assert_allclose(metrics["bandwidth_90deg_hz"]["value"], FN, rtol=0.02)
        np.testing.assert_allclose(metrics["natural_frequency_hz"]["value"], FN, rtol=0.02)
        np.testing.assert_allclose(metrics["damping_ratio"]["value"], ZETA, rtol=0.05)
        assert metrics["bandwidth_3db_hz"]["unit"] == "Hz"

    def test_oscillation_from_a_simulink_structure_with_time(self, capsys, tmp_path):
        t = np.arange(0.0, 4.0, DT)
        wd = 2 * np.pi * 3.0
        tau = np.clip(t - 0.5, 0, None)
        y = 1e6 + 2e5 * np.exp(-0.1 * 2 * np.pi * 3 * tau) * np.cos(wd * tau)
        u = np.where(t < 0.5, 7.0, 6.0)  # valve back to neutral at 0.5 s
        signals = np.zeros((2,), dtype=[("values", object), ("label", object)])
        signals[0] = (u.reshape(-1, 1), "valve_cmd_v")
        signals[1] = (y.reshape(-1, 1), "pressure_b_pa")
        path = tmp_path / "boom.mat"
        scipy.io.savemat(path, {"out": {"time": t.reshape(-1, 1), "signals": signals}})
        metrics = _run_json(capsys, ["analyze", str(path), "--time", "time", "--input",
                                     "valve_cmd_v", "--output", "pressure_b_pa",
                                     "--kind", "oscillation"])
        np.testing.assert_allclose(metrics["frequency_hz"]["value"], 3.0, rtol=0.01)
        zeta = 0.1 * 3.0 / np.hypot(0.1 * 3.0, 3.0)  # σ / sqrt(σ² + wd²) with σ = 0.1·2π·3
        np.testing.assert_allclose(metrics["damping_ratio"]["value"], zeta, rtol=0.02)


class TestReadTrace:
    def test_csv_round_trip(self, step_csv):
        frame = read_trace(step_csv, columns=["pressure_a_pa"])
        assert list(frame.columns)[0] == "time_s"
        np.testing.assert_allclose(frame["pressure_a_pa"], _step_trace()["pressure_a_pa"])

    def test_nan_elsewhere_is_allowed(self, tmp_path):
        frame = _step_trace()
        frame["ref_speed_a_rad_s"] = np.nan  # port A not in speed mode (CONTRACTS.md)
        path = tmp_path / "mixed.csv"
        frame.to_csv(path, index=False)
        assert read_trace(path, columns=["pressure_a_pa"]).shape == frame.shape

    @pytest.mark.parametrize("bad, match", [
        ([0.0, 0.001, 0.001, 0.002], "time is repeated"),
        ([0.0, 0.002, 0.001, 0.003], "not monotonic"),
        ([0.0, np.nan, 0.002, 0.003], "non-finite"),
    ])
    def test_bad_time_names_file_and_column(self, tmp_path, bad, match):
        path = tmp_path / "bad.csv"
        pd.DataFrame({"time_s": bad, "y": [1.0, 2.0, 3.0, 4.0]}).to_csv(path, index=False)
        with pytest.raises(TraceError, match=f"bad.csv, key 'time_s': .*{match}"):
            read_trace(path)

    def test_plain_mat_vectors(self, tmp_path):
        t = np.arange(0.0, 1.0, DT)
        path = tmp_path / "plain.mat"
        scipy.io.savemat(path, {"time_s": t, "a": np.sin(t).reshape(-1, 1), "Ts": DT,
                                "short": np.arange(3.0), "note": "rig 1"})
        frame = read_trace(path, columns=["a"])
        assert list(frame.columns) == ["time_s", "a"]  # scalars, strings, other lengths out
        np.testing.assert_allclose(frame["a"], np.sin(t))

    def test_mat_matrix_columns(self, tmp_path):
        t = np.arange(0.0, 1.0, DT)
        path = tmp_path / "xpc.mat"
        scipy.io.savemat(path, {"time_s": t, "OutputLog": np.c_[t, 2 * t]})
        frame = read_trace(path, columns=["OutputLog_1", "OutputLog_2"])
        np.testing.assert_allclose(frame["OutputLog_2"], 2 * t)

    def test_clashing_struct_fields_get_dotted_names(self, tmp_path):
        t = np.arange(0.0, 1.0, DT)
        path = tmp_path / "two.mat"
        scipy.io.savemat(path, {"a": {"time_s": t, "p": t}, "b": {"p": 2 * t}})
        frame = read_trace(path, columns=["a.p", "b.p"])
        np.testing.assert_allclose(frame["b.p"], 2 * t)

    def test_missing_variable_in_mat(self, tmp_path):
        path = tmp_path / "x.mat"
        scipy.io.savemat(path, {"tout": np.arange(3.0)})
        with pytest.raises(TraceError, match="x.mat, key 'time_s': no variable or field"):
            read_trace(path)

    def test_unsupported_type(self, tmp_path):
        path = tmp_path / "trace.h5"
        path.write_bytes(b"\x89HDF")
        with pytest.raises(TraceError, match="unsupported trace type"):
            read_trace(path)

    def test_a_broken_parquet_file_is_named(self, tmp_path):
        path = tmp_path / "trace.parquet"
        path.write_bytes(b"PAR1")
        with pytest.raises(TraceError, match=r"trace\.parquet: cannot be read as a trace"):
            read_trace(path)
