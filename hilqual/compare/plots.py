"""Plots of a comparison: each experiment's signals from every run's trace, overlaid.

Drawn with the report's own pieces (:mod:`hilqual.report.plots`: units on every axis, legends
outside, min/max envelopes), one colour per run.  Panels, where the runs have them:

- port pressures: the sensor reading of each run (solid), the first run's reference (dashed);
- actuator flow per port, in gpm: a motor rig's ``k_d`` times its reported speed (``k_d`` from
  its results.json rig parameters), a servo-valve rig's servo-pair flow; a flow or speed
  reference dashed;
- the valve command, and the environment's first signal (cylinder velocity, boom angle);
- the frequency responses the runs recorded (Bode magnitude and phase, overlaid).
"""

from __future__ import annotations

import matplotlib.ticker
import numpy as np

from hilqual.errors import TraceError
from hilqual.report.plots import (
    PLAIN,
    Plot,
    axis_label,
    display_signal,
    envelope,
    legend_outside,
    margins,
    message_plot,
)
from hilqual.report.run import inside, read_frequency_response, read_trace_columns

__all__ = ["experiment_plots", "WANTED_COLUMNS"]

PORTS = {"a": "A (rod)", "b": "B (cap)"}
WANTED_COLUMNS = ("valve_cmd_v", "pressure_a_pa", "pressure_b_pa", "ref_pressure_a_pa",
                  "ref_pressure_b_pa", "speed_meas_a_rad_s", "speed_meas_b_rad_s",
                  "ref_speed_a_rad_s", "ref_speed_b_rad_s", "flow_servo_a_m3_s",
                  "flow_servo_b_m3_s", "ref_flow_a_m3_s", "ref_flow_b_m3_s", "env_*")


def _displacement(run) -> float | None:
    """``gear_motor.displacement`` [m^3/rad] of a run's rig parameters, if it wrote them."""
    for entry in run.typed.rig.parameters:
        if entry.get("key") == "gear_motor.displacement":
            return float(entry["value"])
    return None


def _actuator_flow(frame, run, port: str):
    """(actuator flow, its reference) [m^3/s] of one port, or None (see the module)."""
    servo = f"flow_servo_{port}_m3_s"
    if servo in frame.columns:
        return frame[servo].to_numpy(float), frame.get(f"ref_flow_{port}_m3_s")
    speed, k_d = f"speed_meas_{port}_rad_s", _displacement(run)
    if speed in frame.columns and k_d is not None:
        ref = frame.get(f"ref_speed_{port}_rad_s")
        return k_d * frame[speed].to_numpy(float), None if ref is None else k_d * ref
    return None


def _has(values) -> bool:
    return values is not None and bool(np.isfinite(np.asarray(values, float)).any())


def _panels(frames: list) -> list[tuple[str, str]]:
    """The panels the runs have: (kind, column or port)."""
    panels = [("pressure", "")]
    for port in PORTS:
        if any(_actuator_flow(f, run, port) is not None for run, f, _ in frames):
            panels.append(("flow", port))
    if any("valve_cmd_v" in f.columns and np.ptp(f["valve_cmd_v"].to_numpy(float)) > 0
           for _, f, _ in frames):
        panels.append(("valve", "valve_cmd_v"))
    env = next((c for _, f, _ in frames for c in f.columns if c.startswith("env_")), None)
    if env is not None:
        panels.append(("env", env))
    return panels


def _draw_pressure(ax, frames) -> None:
    for n, (run, frame, column) in enumerate(frames):
        t = frame["time_s"].to_numpy(float)
        for port, style in (("a", "-"), ("b", ":")):
            name = f"pressure_{port}_pa"
            if name in frame.columns:
                ax.plot(*envelope(t, display_signal(name, frame[name].to_numpy(float))),
                        color=column.color, ls=style, label=f"{column.short} {PORTS[port]}")
            ref = frame.get(f"ref_pressure_{port}_pa")
            if n == 0 and _has(ref):
                ax.plot(*envelope(t, display_signal(name, ref.to_numpy(float))), color="#444444",
                        ls="--", lw=0.8, label=f"reference {PORTS[port]}")
    ax.set_ylabel(axis_label("x_pa"))


def _draw_flow(ax, frames, port: str) -> None:
    drawn_ref = False
    for run, frame, column in frames:
        found = _actuator_flow(frame, run, port)
        if found is None:
            continue
        t = frame["time_s"].to_numpy(float)
        flow, ref = found
        ax.plot(*envelope(t, display_signal("x_m3_s", flow)), color=column.color,
                label=column.short)
        if not drawn_ref and _has(ref):
            ax.plot(*envelope(t, display_signal("x_m3_s", np.asarray(ref, float))),
                    color=column.color, ls="--", lw=0.8, label=f"{column.short} reference")
            drawn_ref = True
    ax.set_ylabel(f"{PORTS[port]} actuator {axis_label('x_m3_s')}")


def _draw_column(ax, frames, name: str) -> None:
    for _, frame, column in frames:
        if name in frame.columns:
            t = frame["time_s"].to_numpy(float)
            ax.plot(*envelope(t, display_signal(name, frame[name].to_numpy(float))),
                    color=column.color, label=column.short)
    ax.set_ylabel(axis_label(name) if not name.startswith("env_") else
                  f"{name[4:].replace('_', ' ')}")


def _trace_plot(exp_id: str, frames) -> Plot:
    panels = _panels(frames)

    def draw(fig):
        axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False,
                            gridspec_kw=margins(fig, rows=len(panels)))[:, 0]
        for ax, (kind, what) in zip(axes, panels):
            if kind == "pressure":
                _draw_pressure(ax, frames)
            elif kind == "flow":
                _draw_flow(ax, frames, what)
            else:
                _draw_column(ax, frames, what)
            legend_outside(ax)
        axes[0].set_title(f"{exp_id}: every run's trace")
        axes[-1].set_xlabel("time [s]")

    caption = ("Each run in its colour (the tables' columns). Pressures: port A solid, port B "
               "dotted, the first run's references dashed. Actuator flow: a motor's k_d times "
               "its reported speed, a servo-valve rig's servo-pair flow (absorbed from the "
               "port > 0), references dashed.")
    return Plot(f"cmp-{exp_id}-trace", "Time traces", caption, draw, 0.75 + 1.5 * len(panels))


def _bode_plot(exp_id: str, signal: str, responses) -> Plot:
    def draw(fig):
        axes = fig.subplots(2, 1, sharex=True, gridspec_kw=margins(fig, rows=2, hspace_in=0.3))
        for column, frf in responses:
            f, ok = frf["frequency_hz"], frf["coherent"]
            f90 = frf["bandwidth_90deg_hz"]
            label = column.short + (f" ({f90:.3g} Hz)" if np.isfinite(f90) else "")
            axes[0].semilogx(f[ok], frf["magnitude_db"][ok], ".-", ms=2, color=column.color,
                             label=label)
            axes[1].semilogx(f[ok], frf["phase_deg"][ok], ".-", ms=2, color=column.color)
            if np.isfinite(f90):
                for ax in axes:
                    ax.axvline(f90, color=column.color, lw=0.7, ls=":")
        axes[1].axhline(-90.0, color="#444444", ls="--", lw=0.7, label="−90°")
        axes[0].set_ylabel("magnitude [dB]")
        axes[1].set_ylabel("phase [deg]")
        axes[1].set_xlabel("frequency [Hz]")
        axes[1].xaxis.set_major_formatter(PLAIN)
        axes[1].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        for ax in axes:
            legend_outside(ax)
        axes[0].set_title(f"{exp_id}: {signal} (coherent bins)")

    caption = ("The frequency responses the runs recorded (H1 estimate, coherent bins only), "
               "each run in its colour with its −90° bandwidth in the legend (dotted line).")
    return Plot(f"cmp-{exp_id}-bode-{signal}", "Frequency responses", caption, draw, 3.6)


def _frames(exp_id: str, runs) -> tuple[list, list[str]]:
    frames, missing = [], []
    for column in runs:
        exp = column.experiment(exp_id)
        path = inside(column.run.run_dir, exp.trace if exp else None)
        if path is None:
            missing.append(f"{column.label}: no trace")
            continue
        try:
            frames.append((column.run, read_trace_columns(path, WANTED_COLUMNS), column))
        except TraceError as exc:
            missing.append(f"{column.label}: {exc}")
    return frames, missing


def _responses(exp_id: str, runs) -> dict[str, list]:
    """``"output / input"`` -> [(run, frequency response)]: one per run and signal pair (the
    chirp metrics of one pair share their response)."""
    out: dict[str, list] = {}
    for column in runs:
        exp = column.experiment(exp_id)
        seen = set()
        for entry in exp.frequency_responses if exp else []:
            pair = f"{entry.output or '?'} / {entry.input or '?'}"
            path = inside(column.run.run_dir, entry.file)
            if pair in seen or path is None or not path.is_file():
                continue
            try:
                out.setdefault(pair, []).append((column, read_frequency_response(path)))
                seen.add(pair)
            except TraceError:
                continue
    return out


def experiment_plots(exp_id: str, runs) -> tuple[list[Plot], list[str]]:
    """The overlaid plots of one experiment and the runs whose trace could not be read."""
    frames, missing = _frames(exp_id, runs)
    plots = [_trace_plot(exp_id, frames)] if frames else [
        message_plot(f"cmp-{exp_id}-trace", "Time traces", "no run wrote a trace")]
    for signal, responses in _responses(exp_id, runs).items():
        plots.append(_bode_plot(exp_id, signal, responses))
    return plots, missing
