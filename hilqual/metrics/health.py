"""Whole-record health of a trace: requirement H1 of the qualification (REQUIREMENTS.md).

A windowed metric says nothing about what a trace does outside its window; H1 looks at the
whole record.  It holds when

1. **no limit cycle**: after the last command change every oscillation decays -- for each
   monitored sensor signal, the envelope over the last ``window_s`` (1 s) of the record is
   below half the envelope over the ``window_s`` before it, or below that sensor's noise;
2. **no saturation**: each torque command is at its limit for at most ``max_saturated_share``
   (10 %) of the record outside the first ``settle_s`` (0.5 s) after each command change;
3. **no clipped sensor**: no sensor reads its full scale for more than ``max_full_scale_s``
   (5 ms) in a row;
4. **no NaN** in a monitored signal.

The functions take raw arrays (time [s] and signals) and thresholds as keyword arguments,
so they apply to a recorded trace as to a simulated one.  Definitions (documented choices):

- the *envelope* of a window is half the range between the 1st and 99th percentiles of the
  signal in it: the amplitude ``A`` of a sinusoid of a period shorter than the window (to
  within 1 %), robust to a few spikes; no trend is removed (a least-squares line would take
  away most of an oscillation slower than the window, and how much depends on its phase);
- the *noise* of a sensor is given by the caller as an envelope in signal units (the twin
  derives it from its sensor model: 3 standard deviations of the sensor noise, a pure-noise
  window has an envelope of about 2.3 standard deviations);
- a sensor at *full scale* reads at least ``full_scale - tolerance`` (the A/D quantum).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from hilqual.metrics._common import MetricResult

__all__ = [
    "HealthProblem",
    "HealthMetrics",
    "envelope",
    "decay_problem",
    "saturation_problem",
    "full_scale_problem",
    "full_scale_samples",
    "nan_problem",
    "record_health",
    "DECAY_RATIO",
]

#: the last window's envelope must be below this share of the window before it (H1)
DECAY_RATIO = 0.5


@dataclass(frozen=True)
class HealthProblem:
    """One failed health check.

    Attributes
    ----------
    check : str  ``oscillation`` | ``saturation`` | ``full_scale`` | ``nan`` | ``record``
    signal : str  the signal (trace column) it concerns
    reason : str  what was found, with the numbers
    t_start_s, t_end_s : float  the time range it concerns [s]
    """

    check: str
    signal: str
    reason: str
    t_start_s: float
    t_end_s: float

    def to_dict(self) -> dict:
        return {"check": self.check, "signal": self.signal, "reason": self.reason,
                "t_start_s": self.t_start_s, "t_end_s": self.t_end_s}


@dataclass(frozen=True)
class HealthMetrics(MetricResult):
    """The outcome of :func:`record_health`.

    Attributes
    ----------
    passed : bool
        Every check holds.
    problems : tuple of HealthProblem
        The checks that failed (empty when ``passed``).
    saturated_share_pct : Mapping[str, float]
        Share of the counted record each torque signal spent at its limit [%].
    """

    passed: bool
    problems: tuple[HealthProblem, ...] = ()
    saturated_share_pct: Mapping[str, float] = field(default_factory=dict)

    @property
    def reason(self) -> str:  # type: ignore[override]
        return "; ".join(f"{p.check} of {p.signal}: {p.reason}" for p in self.problems)


def envelope(y: np.ndarray) -> float:
    """Half the 1st-99th percentile range of ``y`` [unit of y] (0 for fewer than 2 samples)."""
    if y.size < 2:
        return 0.0
    low, high = np.percentile(y, [1.0, 99.0])
    return 0.5 * float(high - low)


def _shown(value: float, display: tuple[float, str] | None) -> str:
    """A value in the reader's unit (``display`` = (factor, unit)) for a message."""
    if display is None:
        return f"{value:.4g}"
    return f"{value * display[0]:.4g} {display[1]}"


def decay_problem(t, y, *, last_change_s: float, noise_envelope: float, name: str,
                  window_s: float = 1.0, display: tuple[float, str] | None = None
                  ) -> HealthProblem | None:
    """Check 1 of H1 on one signal: does every oscillation decay after the last change?

    Parameters
    ----------
    t, y : array  time [s], signal
    last_change_s : float
        Time of the last command change [s].
    noise_envelope : float
        The sensor's noise as an envelope [unit of y]; a last window below it passes.
    window_s : float, default 1.0
        Length of the two compared windows at the end of the record [s].
    display : (factor, unit), optional
        How a reader's message shows the signal's values (e.g. Pa -> psi).

    Returns
    -------
    None when the check holds; a ``record`` problem when the record ends less than two
    windows after the last change (the check cannot be made); else an ``oscillation``
    problem.
    """
    end = float(t[-1])
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    covered = end + dt - last_change_s  # the last sample stands for one sample period
    if covered < 2.0 * window_s - 1e-6:
        return HealthProblem("record", name, f"the record ends {covered:.3g} s after the last "
                             f"command change ({last_change_s:.3g} s): H1 needs "
                             f"{2 * window_s:g} s to see an oscillation decay",
                             last_change_s, end)
    last = t > end - window_s
    before = (t > end - 2.0 * window_s) & ~last
    env_last, env_before = envelope(y[last]), envelope(y[before])
    if env_last < DECAY_RATIO * env_before or env_last <= noise_envelope:
        return None
    return HealthProblem(
        "oscillation", name,
        f"does not decay after the last command change at {last_change_s:.3g} s: envelope "
        f"{_shown(env_last, display)} over the last {window_s:g} s, "
        f"{_shown(env_before, display)} over the {window_s:g} s before (needs < "
        f"{DECAY_RATIO:g}x, or below the sensor noise {_shown(noise_envelope, display)})",
        end - 2.0 * window_s, end)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the runs of True in ``mask`` (stop exclusive)."""
    padded = np.r_[False, mask, False].astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2], edges[1::2]))


def saturation_problem(t, torque, *, limit: float, change_times: Sequence[float], name: str,
                       settle_s: float = 0.5, max_share: float = 0.10,
                       rtol: float = 1e-6) -> tuple[HealthProblem | None, float]:
    """Check 2 of H1 on one torque command: time at the limit outside the settling windows.

    Parameters
    ----------
    t, torque : array  [s], [N*m]
    limit : float  available torque [N*m]
    change_times : sequence of float  command change times [s]
    settle_s : float  samples within this time after a change are not counted [s]
    max_share : float  largest allowed share of the counted samples [1]

    Returns
    -------
    (problem or None, share [%])
    """
    counted = np.ones(t.size, dtype=bool)
    for tc in change_times:
        counted &= ~((t >= tc) & (t < tc + settle_s))
    at_limit = np.abs(torque) >= limit * (1.0 - rtol)
    n = int(counted.sum())
    share = float((at_limit & counted).sum()) / n if n else 0.0
    if share <= max_share:
        return None, 100.0 * share
    hits = np.flatnonzero(at_limit & counted)
    return HealthProblem(
        "saturation", name,
        f"at its {limit:.4g} limit for {100 * share:.3g} % of the record outside the first "
        f"{settle_s:g} s after each command change (at most {100 * max_share:g} %)",
        float(t[hits[0]]), float(t[hits[-1]])), 100.0 * share


def full_scale_samples(y, *, full_scale: float, tolerance: float = 0.0) -> np.ndarray:
    """Mask of the samples of a sensor reading at its full scale (``>= full_scale - tolerance``)."""
    return np.asarray(y) >= full_scale - tolerance


def full_scale_problem(t, y, *, full_scale: float, name: str, tolerance: float = 0.0,
                       max_run_s: float = 0.005, display: tuple[float, str] | None = None
                       ) -> HealthProblem | None:
    """Check 3 of H1 on one sensor: at its full scale for more than ``max_run_s`` in a row?

    A run of ``n`` samples at full scale lasts ``n`` sample periods.
    """
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    runs = _runs(full_scale_samples(y, full_scale=full_scale, tolerance=tolerance))
    long = [(a, b) for a, b in runs if (b - a) * dt > max_run_s + 1e-12]
    if not long:
        return None
    a, b = max(long, key=lambda r: r[1] - r[0])
    total = sum(b_ - a_ for a_, b_ in runs)
    return HealthProblem(
        "full_scale", name,
        f"at its {_shown(full_scale, display)} full scale for {(b - a) * dt * 1e3:.0f} ms in a row "
        f"({total} samples in {len(runs)} runs; at most {max_run_s * 1e3:g} ms in a row)",
        float(t[a]), float(t[b - 1]))


def nan_problem(t, y, *, name: str) -> HealthProblem | None:
    """Check 4 of H1: a NaN (or infinity) in a monitored signal."""
    bad = ~np.isfinite(np.asarray(y, dtype=float))
    if not bad.any():
        return None
    k = np.flatnonzero(bad)
    return HealthProblem("nan", name, f"{k.size} non-finite samples", float(t[k[0]]),
                         float(t[k[-1]]))


def record_health(t, *, oscillation: Mapping[str, tuple[np.ndarray, float]],
                  torque: Mapping[str, tuple[np.ndarray, float]],
                  full_scale: Mapping[str, tuple[np.ndarray, float, float]],
                  change_times: Sequence[float], window_s: float = 1.0,
                  settle_s: float = 0.5, max_saturated_share: float = 0.10,
                  max_full_scale_s: float = 0.005,
                  display: Mapping[str, tuple[float, str]] | None = None) -> HealthMetrics:
    """Requirement H1 on a whole record.

    Parameters
    ----------
    t : array  time [s], strictly increasing
    oscillation : {name: (signal, noise envelope)}
        Sensor signals checked for a decaying oscillation (check 1) and for NaN (check 4).
    torque : {name: (torque command [N*m], limit [N*m])}
        Checked for saturation (check 2) and NaN.
    full_scale : {name: (reading, full scale, tolerance)}
        Sensors checked for a clipped reading (check 3).
    change_times : sequence of float
        Times of the command changes [s] (valve command, port references, switches); the
        record's start counts as one.
    display : {name: (factor, unit)}, optional
        How messages show a signal's values (thresholds and checks stay in its own unit).
    """
    display = display or {}
    t = np.asarray(t, dtype=float)
    changes = sorted({0.0, *[float(c) for c in change_times if c <= t[-1]]})
    problems: list[HealthProblem] = []
    shares: dict[str, float] = {}
    for name, (y, _) in {**oscillation, **{k: (v[0], None) for k, v in torque.items()}}.items():
        problem = nan_problem(t, y, name=name)
        if problem is not None:
            problems.append(problem)
    bad = {p.signal for p in problems}
    for name, (y, noise) in oscillation.items():
        if name not in bad:
            problem = decay_problem(t, np.asarray(y, float), last_change_s=changes[-1],
                                    noise_envelope=noise, name=name, window_s=window_s,
                                    display=display.get(name))
            problems += [problem] if problem else []
    for name, (y, limit) in torque.items():
        if name not in bad:
            problem, shares[name] = saturation_problem(
                t, np.asarray(y, float), limit=limit, change_times=changes, name=name,
                settle_s=settle_s, max_share=max_saturated_share)
            problems += [problem] if problem else []
    for name, (y, scale, tolerance) in full_scale.items():
        problem = full_scale_problem(t, y, full_scale=scale, name=name, tolerance=tolerance,
                                     max_run_s=max_full_scale_s, display=display.get(name))
        problems += [problem] if problem else []
    return HealthMetrics(not problems, tuple(problems), shares)
