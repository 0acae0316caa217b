"""The report's plots: units on every axis, legends outside the data, the settling band the
metric used, health ranges shaded, frequency responses drawn from the run's file as written."""

import matplotlib
import numpy as np
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from hilqual.report import plots
from hilqual.report.html import PLOT_WIDTH_IN
from hilqual.report.sections import step_marks
from hilqual.units import psi_to_pa, rad_s_to_normalized


def _draw(plot):
    with matplotlib.rc_context(plots.RC_PARAMS):
        fig = Figure(figsize=(PLOT_WIDTH_IN, plot.height_in))
        FigureCanvasAgg(fig)
        plot.draw(fig)
        fig.canvas.draw()
    return fig


def _step_frame():
    t = np.arange(0, 3.0, 1e-3)
    ref = np.where(t >= 1.0, psi_to_pa(500.0), psi_to_pa(300.0))
    nan = np.full(t.size, np.nan)
    return pd.DataFrame({"time_s": t, "ref_pressure_b_pa": ref, "pressure_b_pa": ref * 1.001,
                         "pressure_a_pa": np.full(t.size, psi_to_pa(50.0)),
                         "ref_speed_a_rad_s": np.where(t >= 2.0, -31.4, 0.0),
                         "speed_meas_a_rad_s": np.where(t >= 2.0, -31.0, 0.0),
                         "ref_pressure_a_pa": nan, "valve_cmd_v": np.where(t > 0.5, 5.2, 6.0),
                         "torque_cmd_b_nm": np.sin(t), "torque_cmd_a_nm": np.cos(t)})


@pytest.fixture(scope="module")
def trace_fig():
    marks = plots.StepMarks(band=0.05, settled=[(1.0, 0.041, "settling_time_s")],
                            columns=frozenset({"pressure_b_pa"}))
    return _draw(plots.time_trace(_step_frame(), "P3-demo", marks, [(2.2, 2.8, "health: nan")]))


def test_every_axis_has_quantity_and_display_unit(trace_fig):
    labels = [ax.get_ylabel() for ax in trace_fig.axes]
    assert labels == ["speed [normalized]", "pressure [psi]", "valve command [V]",
                      "torque [N·m]"]
    assert all(ax.get_xlabel() in ("", "time [s]") for ax in trace_fig.axes)
    assert trace_fig.axes[-1].get_xlabel() == "time [s]"


def test_values_in_display_units(trace_fig):
    pressure = trace_fig.axes[1]
    ys = np.concatenate([line.get_ydata() for line in pressure.get_lines()
                         if line.get_label().startswith("B (cap) pressure")])
    np.testing.assert_allclose([ys.min(), ys.max()], [300.0, 500.5], rtol=1e-6)  # psi
    speed = trace_fig.axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(speed.min(), rad_s_to_normalized(-31.0), rtol=1e-9)


def test_legends_stand_outside_the_axes(trace_fig):
    renderer = trace_fig.canvas.get_renderer()
    for ax in trace_fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        box, frame = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
        assert box.x0 >= frame.x1, ax.get_ylabel()
        assert box.x1 <= trace_fig.bbox.x1 + 1, "inside the figure"
        assert not any("_pa" in t.get_text() or "_rad_s" in t.get_text()
                       for t in legend.get_texts())


def test_settling_band_is_the_metric_band(trace_fig):
    """±5 % of the 200 psi step around 500 psi on the pressure axis only (options.band)."""
    pressure = trace_fig.axes[1]
    bands = [c for c in pressure.collections if isinstance(c, PolyCollection)
             and c.get_label().endswith("settling band")]
    assert len(bands) == 1 and bands[0].get_label() == "±5 % settling band"
    ys = bands[0].get_paths()[0].vertices[:, 1]
    np.testing.assert_allclose([ys.min(), ys.max()], [490.0, 510.0], rtol=1e-9)
    speed = trace_fig.axes[0]
    assert not any(c.get_label().endswith("settling band") for c in speed.collections)
    settled = [line for line in pressure.get_lines() if line.get_label().startswith("settling")]
    np.testing.assert_allclose(settled[0].get_xdata()[0], 1.041)   # t_step + settling time
    assert settled[0].get_label() == "settling_time_s = 41 ms"


def test_health_range_shaded_on_every_panel(trace_fig):
    for ax in trace_fig.axes:
        spans = [p for p in ax.patches if p.get_facecolor()[0] > 0.8]   # the red of HEALTH
        assert len(spans) == 1, ax.get_ylabel()
        np.testing.assert_allclose([spans[0].get_x(), spans[0].get_x() + spans[0].get_width()],
                                   [2.2, 2.8])
    assert "health: nan" in [t.get_text() for t in trace_fig.axes[0].get_legend().get_texts()]


def test_step_marks_read_from_the_metrics():
    metrics = {"settling_time_s": {"value": 0.041, "kind": "step", "output": "speed_meas_a_rad_s",
                                   "options": {"t_step": "1 s", "band": 0.05}},
               "overshoot_pct": {"value": 3.0, "kind": "step",
                                 "options": {"t_step": "1 s", "band": 0.05,
                                             "field": "overshoot_pct"}}}
    marks = step_marks({"metrics": metrics})
    assert marks.band == 0.05 and marks.columns == {"speed_meas_a_rad_s"}
    assert marks.settled == [(1.0, 0.041, "settling_time_s")]
    default = step_marks({"metrics": {"settling_time_s": {"value": 0.3, "kind": "step",
                                                           "options": {"t_step": "2 s"}}}})
    assert default.band == 0.02                     # the metric's default band
    schema_1 = step_marks({"metrics": {"settling_time_s": {"value": 0.3, "unit": "s"}}})
    assert schema_1.band is None and "not drawn" in schema_1.note


def test_step_marks_parse_no_unit_for_a_metric_without_a_step_time(monkeypatch):
    """A step metric without ``t_step`` (a ratio of two settling times) is not parsed: the
    report reads its step times without building the unit registry."""
    from hilqual import _units_pint, units

    def no_registry():
        raise AssertionError("the unit registry was asked")

    monkeypatch.setattr(_units_pint, "registry", no_registry)
    monkeypatch.setattr(units, "registry", no_registry)
    ratio = {"value": 1.4, "kind": "step",
             "options": {"of": ["settling_time_down_s", "settling_time_up_s"], "op": "ratio"}}
    marks = step_marks({"metrics": {"settling_time_down_to_up_ratio": ratio,
                                    "odd_step_s": {"value": 1.0, "kind": "step",
                                                   "options": {"t_step": ["1 s", "2 s"]}}}})
    assert marks.band == 0.02 and marks.settled == []


def test_bode_draws_the_file_as_written():
    f = np.geomspace(0.5, 40.0, 30)
    frf = {"frequency_hz": f, "magnitude_db": -f / 4, "phase_deg": -9.0 * f,
           "coherence": np.linspace(1, 0.5, 30), "coherent": f < 20,
           "bandwidth_90deg_hz": 10.0, "bandwidth_3db_hz": float("nan")}
    fig = _draw(plots.bode_plot(frf, "S1-demo", "ref_speed_a_rad_s", "speed_meas_a_rad_s"))
    magnitude, phase, coherence = fig.axes
    coherent = [line for line in magnitude.get_lines() if line.get_label() == "coherent bins"]
    np.testing.assert_array_equal(coherent[0].get_xdata(), f[f < 20])
    np.testing.assert_array_equal(coherent[0].get_ydata(), -f[f < 20] / 4)
    assert [ax.get_ylabel() for ax in fig.axes] == ["magnitude [dB]", "phase [deg]",
                                                     "coherence [1]"]
    labels = [t.get_text() for t in magnitude.get_legend().get_texts()]
    assert "−90° bandwidth 10 Hz" in labels and not any("3 dB" in t for t in labels)


def test_bode_axes_span_the_coherent_bins_not_the_wild_ones():
    """A non-coherent bin far off (noise over a vanishing input) runs off the axes; the
    coherent curve, 0 dB, −3 dB, 0° and −90° stay on them."""
    f = np.geomspace(0.5, 400.0, 60)
    coherent = f < 30
    mag, phase = np.where(coherent, -f / 10, 45.0), np.where(coherent, -6.0 * f, -6000.0)
    frf = {"frequency_hz": f, "magnitude_db": mag, "phase_deg": phase,
           "coherence": np.where(coherent, 0.99, 0.2), "coherent": coherent,
           "bandwidth_90deg_hz": 15.0, "bandwidth_3db_hz": float("nan")}
    magnitude, phase_axis, _ = _draw(plots.bode_plot(frf, "S1-demo", "ref_speed_a_rad_s",
                                                     "speed_meas_a_rad_s")).axes
    low, high = phase_axis.get_ylim()
    assert low <= (-6.0 * f[coherent]).min() and high >= 0.0 and low > -6000.0
    low, high = magnitude.get_ylim()
    assert low <= (-f[coherent] / 10).min() and 0.0 <= high < 45.0


@pytest.mark.parametrize("column, label", [
    ("pressure_a_pa", "pressure [psi]"), ("ref_speed_b_rad_s", "speed [normalized]"),
    ("supply_flow_m3_s", "flow [gpm]"), ("torque_amp_a_nm", "torque [N·m]"),
    ("valve_cmd_v", "valve command [V]"), ("oil_temp_c", "temperature [°C]"),
    ("env_velocity_m_s", "velocity [m/s]")])
def test_axis_label(column, label):
    assert plots.axis_label(column) == label


@pytest.mark.parametrize("column, label", [
    ("pressure_a_pa", "A (rod) pressure (sensor)"), ("ref_pressure_b_pa",
                                                     "B (cap) pressure reference"),
    ("speed_meas_a_rad_s", "A (rod) speed (amplifier)"), ("valve_cmd_v", "valve command"),
    ("torque_cmd_b_nm", "B (cap) torque command"), ("env_velocity_m_s", "environment velocity")])
def test_signal_label(column, label):
    assert plots.signal_label(column) == label


def test_tick_labels_without_tick_marks(trace_fig):
    """The grid shows the ticks; their labels are drawn, their marks (SVG <use>) are not."""
    for ax in trace_fig.axes:
        assert [t for t in ax.get_yticklabels() if t.get_visible() and t.get_text()]
    assert [t for t in trace_fig.axes[-1].get_xticklabels() if t.get_text()]


def test_slim_svg_keeps_the_drawing():
    import io
    import xml.etree.ElementTree as ET

    from hilqual.report.html import plot_svg, slim_svg

    svg = plot_svg(plots.time_trace(_step_frame(), "P3-demo"))
    root = ET.fromstring(svg)                            # well-formed
    tags = [el.tag.split("}")[1] for el in root.iter()]
    assert "metadata" not in tags and tags.count("text") > 20 and "use" not in tags
    assert not [el for el in root.iter() if el.tag.endswith("}g") and set(el.attrib) == {"id"}]
    fig = Figure()
    fig.subplots().plot([1, 2])
    buf = io.BytesIO()
    fig.savefig(buf, format="svg")
    full = buf.getvalue()
    paths = ET.fromstring(full).iter("{http://www.w3.org/2000/svg}path")
    slim_paths = ET.fromstring(slim_svg(full)).iter("{http://www.w3.org/2000/svg}path")
    assert [p.attrib for p in paths] == [p.attrib for p in slim_paths]
    assert slim_svg(b"<svg>\n<g id='x'>\n</svg>") == b"<svg>\n<g id='x'>\n</svg>"  # unbalanced
