"""What S1, S3 and P4 measure on the known-answer rig of fmu_models.py, from its transfer
functions alone, and the verdicts those values give.

The rig: each port's speed and pressure follow their reference through a pure delay and a
second order (``fmu_models.SPEED``, ``fmu_models.PRESSURE``), sampled at 1 kHz with a
zero-order hold; the torque command is ``INERTIA * d(speed)/dt``.
"""

from __future__ import annotations

import numpy as np

from fmu_models import INERTIA, PRESSURE, SPEED, Channel, analytic_bandwidth_hz, analytic_settling_time_s
from hilqual.catalogue.loader import resolve_criteria
from hilqual.metrics.frequency import SLOPE_BAND
from hilqual.qualify.criteria import evaluate

__all__ = ["DT", "KNOWN_IDS", "known_metrics", "UNCERTAINTY", "known_verdicts"]

DT = 1e-3  # [s] controller and communication step (thesis p. 57)
KNOWN_IDS = ("P4-pressure-chirp-flow", "S1-speed-chirp", "S3-speed-step")

#: how far a measurement may be from its known value [1, relative] ...
UNCERTAINTY = {
    "bandwidth_90deg_hz": 0.03,             # the -90 deg frequency within 3 %
    "torque_share_at_bandwidth_pct": 0.03,  # the peak over two periods of a chirp whose
                                            # J*w*|G| grows by about 2 % across them
    "magnitude_slope_db_per_decade": 0.08,  # Welch bins, coherence mask: 3 of 40 dB/decade
}
#: ... or absolutely [s]: one sample for times read on a 1 kHz trace
ABSOLUTE = {"settling_time_s": DT, "delay_s": DT}


def torque_share_at_bandwidth_pct(channel: Channel, amplitude_rad_s: float,
                                  torque_limit_nm: float, dt: float = DT) -> float:
    """Peak torque command [% of the torque limit] while a speed chirp of ``amplitude_rad_s``
    [rad/s] through ``channel`` passes its -90 deg frequency (thesis Fig. 35, S2):
    ``J * A * w * |G(e^{j w dt})|``, the quasi-steady sine (the chirp sweeps 2.5 Hz/s,
    slowly against an 11 Hz period)."""
    w = 2.0 * np.pi * analytic_bandwidth_hz(channel, dt)
    gain = abs(channel.sampled(dt)(np.exp(1j * w * dt)))
    return float(100.0 * INERTIA * amplitude_rad_s * w * gain / torque_limit_nm)


def magnitude_slope_db_per_decade(channel: Channel, f_max_hz: float, dt: float = DT) -> float:
    """Least-squares slope [dB/decade] of the sampled magnitude against log10 f over 2 to 10
    times the -90 deg frequency, up to the chirp's last frequency ``f_max_hz`` [Hz]: the
    metric's definition (hilqual.metrics.frequency.magnitude_slope) on the exact response."""
    f90 = analytic_bandwidth_hz(channel, dt)
    f = np.linspace(SLOPE_BAND[0] * f90, min(SLOPE_BAND[1] * f90, f_max_hz), 400)
    magnitude_db = 20.0 * np.log10(np.abs(channel.sampled(dt)(np.exp(2j * np.pi * f * dt))))
    return float(np.polyfit(np.log10(f), magnitude_db, 1)[0])


def known_metrics(spec, torque_limit_nm: float) -> dict[str, float]:
    """The metrics of experiment ``spec`` (S1, S3 or P4 of the catalogue) on the known rig."""
    if spec.id.startswith("S1"):
        return {"bandwidth_90deg_hz": analytic_bandwidth_hz(SPEED, DT),
                "torque_share_at_bandwidth_pct": torque_share_at_bandwidth_pct(
                    SPEED, spec.ports.a.reference.amplitude, torque_limit_nm)}
    if spec.id.startswith("S3"):
        band = float(spec.metric("settling_time_s").options["band"])
        # the input set at t reaches the output read one step later (zero-order hold)
        return {"settling_time_s": analytic_settling_time_s(SPEED, band),
                "delay_s": SPEED.delay_s + DT}
    if spec.id.startswith("P4"):
        return {"bandwidth_90deg_hz": analytic_bandwidth_hz(PRESSURE, DT),
                "magnitude_slope_db_per_decade": magnitude_slope_db_per_decade(
                    PRESSURE, spec.ports.a.reference.f1)}
    raise KeyError(spec.id)


def _spread(metric: str, value: float) -> tuple[float, float]:
    half = ABSOLUTE.get(metric, UNCERTAINTY.get(metric, 0.0) * abs(value))
    return value - half, value + half


def known_verdicts(spec, figures, known: dict[str, float]) -> list[tuple[str, str, str]]:
    """(figure, metric, verdict) of every criterion of ``spec`` on the known values.

    Raises AssertionError when a known value lies so near a band edge that a measurement
    within its uncertainty could get the other verdict (the comparison would say nothing).
    """
    out = []
    for rc in resolve_criteria(spec, figures):
        verdicts = {evaluate(rc.band, v, figure=rc.figure, metric=rc.metric, kind=rc.kind).verdict
                    for v in (known[rc.metric], *_spread(rc.metric, known[rc.metric]))}
        assert len(verdicts) == 1, f"{rc.figure}:{rc.metric} known value at a band edge"
        out.append((rc.figure, rc.metric, verdicts.pop()))
    return out
