"""hilqual.qualify.measure on synthetic traces with known answers (no simulation)."""

import math

import numpy as np
import pandas as pd
import pytest

from hilqual.catalogue.loader import load_experiment
from hilqual.catalogue.schema import MetricSpec
from hilqual.qualify.measure import Measurement, measure_one
from hilqual.qualify.rigview import twin_view
from hilqual.units import metric_unit
from hilqual.rig import load_rig
from hilqual.units import PSI_PA

from suite_helpers import DATA

PSI = PSI_PA  # [Pa]
T = np.arange(0, 4.0, 0.001)


@pytest.fixture(scope="module")
def context():
    return load_experiment(DATA / "ok" / "K3-speed-chirp-short.toml"), load_rig()


def _measure(context, trace, done=None, **spec):
    experiment, rig = context
    return measure_one(MetricSpec(**spec), experiment, trace, twin_view(rig), done or {})


def test_unit_from_the_longest_suffix():
    assert metric_unit("pressure_slope_rod_psi_s") == "psi/s"
    assert metric_unit("settling_time_s") == "s"
    assert metric_unit("magnitude_slope_db_per_decade") == "dB/decade"


def test_slope_and_mean_convert_pa_to_psi(context):
    trace = pd.DataFrame({"time_s": T, "p_pa": 100 * PSI + 25 * PSI * T, "q_pa": 0 * T})
    slope = _measure(context, trace, name="pressure_slope_rod_psi_s", kind="slope", output="p_pa")
    np.testing.assert_allclose(slope.value, 25.0, rtol=1e-9)  # exact line: rounding only
    assert slope.unit == "psi/s"
    mean = _measure(context, trace, name="mean_difference_psi", kind="mean", output="p_pa",
                    window=("1 s", "3 s"), options={"minus": "q_pa"})
    np.testing.assert_allclose(mean.value, 150.0, rtol=1e-6)  # mean of 100 + 25 t over 1-3 s


def test_first_order_step_settling_and_delay(context):
    tau, t_step = 0.05, 1.0
    y = np.where(T >= t_step, 1 - np.exp(-(T - t_step) / tau), 0.0)
    u = np.where(T >= t_step, 1.0, 0.0)
    trace = pd.DataFrame({"time_s": T, "u": u, "y": y})
    settling = _measure(context, trace, name="settling_time_s", kind="step", input="u",
                        output="y", options={"t_step": "1 s", "band": 0.05})
    # ±5 % of a first-order step: t = tau ln 20, within one 1 ms sample
    np.testing.assert_allclose(settling.value, tau * math.log(20), atol=0.0011)
    delay = _measure(context, trace, name="delay_s", kind="delay", output="y",
                     options={"t_step": "1 s"})
    np.testing.assert_allclose(delay.value, 0.001, atol=1e-12)  # first change one sample on


def test_derived_ratio_and_missing_input(context):
    done = {"a_s": Measurement(0.4, "s"), "b_s": Measurement(0.2, "s"),
            "c_s": Measurement(math.nan, "s", "why")}
    trace = pd.DataFrame({"time_s": T})
    ratio = _measure(context, trace, done, name="x_ratio", kind="step",
                     options={"of": ["a_s", "b_s"], "op": "ratio"})
    assert ratio.value == pytest.approx(2.0)
    missing = _measure(context, trace, done, name="y_ratio", kind="step",
                       options={"of": ["a_s", "c_s"]})
    assert math.isnan(missing.value) and "c_s" in missing.reason


def test_smoothing_removes_white_noise_before_peak_to_peak(context):
    rng = np.random.default_rng(0)
    level = np.where(T < 2, 200 * PSI, 1000 * PSI)
    noisy = level + rng.normal(0, 7.5 * PSI, T.size)
    trace = pd.DataFrame({"time_s": T, "ref": level, "p": noisy})
    raw = _measure(context, trace, name="variation_psi", kind="steady_state", input="ref",
                   output="p", options={"statistic": "variation"})
    smooth = _measure(context, trace, name="variation_psi", kind="steady_state", input="ref",
                      output="p", options={"statistic": "variation", "smooth": "25 ms"})
    assert raw.value > 40          # ≈ 6-7 σ of 7.5 psi over 1000 samples
    assert smooth.value < raw.value / 3   # 25 samples average: σ / 5


def test_rig_parameter_conversions(context):
    trace = pd.DataFrame({"time_s": T})
    speed = _measure(context, trace, name="motor_nominal_speed_rpm", kind="rig_parameter",
                     options={"parameter": "motor.nominal_speed", "from_unit": "rad/s"})
    np.testing.assert_allclose(speed.value, 3000.0, rtol=1e-9)
    start = _measure(context, trace, name="valve_flow_start_v", kind="rig_parameter",
                     options={"parameter": "valve.neutral_command",
                              "minus_parameter": "valve.deadband"})
    np.testing.assert_allclose(start.value, 5.5, rtol=1e-12)


def test_missing_reference_data_is_nan_with_reason(context):
    trace = pd.DataFrame({"time_s": T, "p": 0 * T})
    ratio = _measure(context, trace, name="peak_to_reference_ratio", kind="compare_reference",
                     output="p", options={"reference": "no-such-file.csv"})
    assert math.isnan(ratio.value) and "no measured or digitised reference" in ratio.reason


def test_synthetic_reference_is_refused_for_verdicts(context):
    trace = pd.DataFrame({"time_s": T, "pressure_b_pa": 0 * T})
    ratio = _measure(context, trace, name="peak_to_reference_ratio", kind="compare_reference",
                     output="pressure_b_pa",
                     options={"reference": "synthetic_fig57_raise_lower.csv"})
    assert math.isnan(ratio.value) and "synthetic: refused" in ratio.reason


def _measured_reference(tmp_path, monkeypatch, kind="measured"):
    """The bundled synthetic trace copied as if it were a measured recording."""
    import hilqual.qualify.kinds.rig as measure_module  # where compare_reference reads its data
    from hilqual.qualify.reference import BACKHOE_DATA

    source = BACKHOE_DATA / "traces" / "synthetic_fig57_raise_lower"
    folder = tmp_path / "traces"
    folder.mkdir()
    (folder / "fig57_recording.csv").write_bytes(source.with_suffix(".csv").read_bytes())
    sidecar = source.with_name(source.name + ".provenance.toml").read_text()
    (folder / "fig57_recording.provenance.toml").write_text(
        sidecar.replace('kind = "synthetic"', f'kind = "{kind}"'))
    monkeypatch.setattr(measure_module, "BACKHOE_DATA", tmp_path)
    return pd.read_csv(folder / "fig57_recording.csv")


def test_measured_reference_ratio_of_peaks_through_the_sidecar_columns(context, tmp_path,
                                                                       monkeypatch):
    reference = _measured_reference(tmp_path, monkeypatch)
    trace = pd.DataFrame({"time_s": T, "pressure_b_pa": 1.0e6 * np.sin(T)})
    ratio = _measure(context, trace, name="peak_to_reference_ratio", kind="compare_reference",
                     output="pressure_b_pa", options={"reference": "fig57_recording.csv"})
    # pressure_b_pa is the cap side: the sidecar maps pressure_cap_pa to it
    expected = 1.0e6 * np.sin(T).max() / reference["pressure_cap_pa"].max()
    np.testing.assert_allclose(ratio.value, expected, rtol=1e-12)


def test_invalid_reference_is_nan_naming_the_problem(context, tmp_path, monkeypatch):
    _measured_reference(tmp_path, monkeypatch, kind="guessed")
    trace = pd.DataFrame({"time_s": T, "pressure_b_pa": 0 * T})
    ratio = _measure(context, trace, name="peak_to_reference_ratio", kind="compare_reference",
                     output="pressure_b_pa", options={"reference": "fig57_recording.csv"})
    assert math.isnan(ratio.value) and "reference refused" in ratio.reason
    assert "kind must be one of" in ratio.reason


def test_emulation_figure_needs_an_environment(context):
    trace = pd.DataFrame({"time_s": T})
    gain = _measure(context, trace, name="loop_gain_ratio", kind="emulation",
                    options={"quantity": "loop_gain_ratio"})
    assert math.isnan(gain.value) and "no [environment]" in gain.reason


def test_emulation_figure_unknown_quantity_is_refused_by_the_spec(context):
    """The options are typed: an unknown quantity fails when the spec is read, not later."""
    with pytest.raises(ValueError, match="options.quantity: Input should be 'loop_gain_ratio'"):
        MetricSpec(name="stiffness_ratio", kind="emulation", options={"quantity": "stiffness"})


def test_frequency_and_decay_time_of_one_signal_share_one_fit(context):
    """A damped sinusoid of known frequency and damping: ``frequency_hz`` and ``decay_time_s``
    read one fit (one memo entry) and give what each gives alone."""
    f, zeta = 4.0, 0.05
    wn = 2 * math.pi * f / math.sqrt(1 - zeta**2)
    t = np.arange(0, 6.0, 0.001)
    y = np.where(t >= 1.0, np.exp(-zeta * wn * (t - 1.0)) * np.sin(2 * math.pi * f * (t - 1.0)), 0.0)
    trace = pd.DataFrame({"time_s": t, "y": y})
    specs = {name: dict(name=name, kind="oscillation", output="y", window=("1 s", "6 s"),
                        options={"field": name}) for name in ("frequency_hz", "decay_time_s")}
    memo, done = {}, {}
    experiment, rig = context
    shared = {name: measure_one(MetricSpec(**spec), experiment, trace, twin_view(rig), done, memo)
              for name, spec in specs.items()}
    alone = {name: _measure(context, trace, **spec) for name, spec in specs.items()}
    fits = [key for key in memo if key != "arrays"]  # beside the trace columns read once
    assert len(fits) == 1
    assert shared == alone
    np.testing.assert_allclose(shared["frequency_hz"].value, f, rtol=0.01)
    np.testing.assert_allclose(shared["decay_time_s"].value, 1 / (zeta * wn), rtol=0.05)


def test_a_motor_and_the_worse_motor_share_one_tracking_error(context):
    """Motor A's NRMSE and the worse of A and B read A's errors once (one memo entry per
    pair), and each metric is what it is alone: B tracks worse, so the worse motor's is B's."""
    ref = np.sin(2 * math.pi * T)
    trace = pd.DataFrame({"time_s": T, "ref_a": ref, "meas_a": ref + 0.01 * np.cos(7 * T),
                          "ref_b": ref, "meas_b": ref + 0.03 * np.cos(5 * T)})
    window = ("1 s", "4 s")
    specs = {"nrmse_a_pct": dict(pairs=[]),
             "nrmse_worse_motor_pct": dict(pairs=[["ref_b", "meas_b"]])}
    specs = {name: dict(name=name, kind="tracking", input="ref_a", output="meas_a",
                        window=window, options={"statistic": "nrmse_pct", **options})
             for name, options in specs.items()}
    memo, done = {}, {}
    experiment, rig = context
    shared = {name: measure_one(MetricSpec(**spec), experiment, trace, twin_view(rig), done, memo)
              for name, spec in specs.items()}
    alone = {name: _measure(context, trace, **spec) for name, spec in specs.items()}
    assert shared == alone
    assert len([key for key in memo if key[0] == "tracking"]) == 2  # pairs A and B
    b = _measure(context, trace, name="nrmse_b_pct", kind="tracking", input="ref_b",
                 output="meas_b", window=window, options={"statistic": "nrmse_pct"})
    assert shared["nrmse_worse_motor_pct"] == b
    assert shared["nrmse_a_pct"].value < b.value
