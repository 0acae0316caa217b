"""Whole-record health of a trace: requirement H1 of the qualification (its figures.toml row).

A windowed metric says nothing about what a trace does outside its window; H1 looks at the
whole record.  It holds when

1. **no limit cycle**: after the last command change every oscillation of a measured
   pressure and speed decays -- its envelope over the last ``window_s`` (1 s) of the record
   is below half the envelope over the ``window_s`` before it, or below a floor.  On a rig
   that can run quiet (sensor noise, quantisation and gear ripple off) the check reads the
   quiet re-run of the same experiment, with the floors :data:`QUIET_FLOOR_PRESSURE_PA` and
   :data:`QUIET_FLOOR_SPEED_RAD_S` (a failure there is a *limit cycle*), and the record
   itself fails only where its own non-decaying envelope exceeds
   :data:`RECORD_SHARE_WITH_QUIET` of the sensor's full scale; on any other rig it reads the
   record with a floor of :data:`RECORD_SHARE_ALONE` of the full scale;
2. **no saturation**: each torque command is at its limit for at most ``max_saturated_share``
   (10 %) of the record outside the first ``settle_s`` (0.5 s) after each command change;
3. **no clipped sensor**: no sensor reads its full scale for more than ``max_full_scale_s``
   (5 ms) in a row;
4. **no NaN** in a monitored signal.

Checks 2-4 always read the record.  The functions take raw arrays (time [s] and signals)
and thresholds as keyword arguments, so they apply to a recorded trace as to a simulated
one.  Definitions:

- the *envelope* of a window is half its peak-to-peak after removing the least-squares
  straight line through it (:func:`envelope`): the amplitude of a sinusoid of a period
  shorter than the window, and no share of a slow drift of the operating point;
- a sensor at *full scale* reads at least ``full_scale - tolerance`` (the A/D quantum).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from hilqual.metrics._common import MetricResult
from hilqual.metrics.noise import detrended_peak_to_peak

__all__ = [
    "HealthProblem",
    "DecayCheck",
    "HealthMetrics",
    "envelope",
    "decay_check",
    "decay_problem",
    "saturation_problem",
    "full_scale_problem",
    "full_scale_samples",
    "nan_problem",
    "record_health",
    "with_quiet",
    "DECAY_RATIO",
    "QUIET_FLOOR_PRESSURE_PA",
    "QUIET_FLOOR_SPEED_RAD_S",
    "RECORD_SHARE_WITH_QUIET",
    "RECORD_SHARE_ALONE",
    "CHECK_LABELS",
]

#: the last window's envelope must be below this share of the window before it (H1)
DECAY_RATIO = 0.5
#: floor of the limit-cycle check on a quiet re-run, pressures: 1 psi [Pa] (H1)
QUIET_FLOOR_PRESSURE_PA = 6894.757293168
#: floor of the limit-cycle check on a quiet re-run, motor speeds [rad/s] (H1)
QUIET_FLOOR_SPEED_RAD_S = 0.02
#: beside a quiet re-run, the record fails where its non-decaying envelope exceeds this share
#: of the sensor's full scale: variations the thesis calls a failure to hold (p. 49; H1)
RECORD_SHARE_WITH_QUIET = 0.03
#: without a quiet re-run, the floor is this share of the full scale: the real rig's noise,
#: "less than 1% of maximum signal level" (p. 24; H1)
RECORD_SHARE_ALONE = 0.01


#: a reader's word for each check's failure (a ``limit_cycle`` is found only on a quiet re-run)
CHECK_LABELS = {"limit_cycle": "limit cycle", "oscillation": "oscillating",
                "saturation": "saturated", "full_scale": "clipped", "nan": "non-finite",
                "record": "record too short", "quiet": "no quiet re-run"}


@dataclass(frozen=True)
class HealthProblem:
    """One failed health check.

    Attributes
    ----------
    check : str
        ``limit_cycle`` (check 1 on a quiet re-run) | ``oscillation`` (check 1 on the
        record) | ``saturation`` | ``full_scale`` | ``nan`` | ``record`` (too short to judge)
        | ``quiet`` (the quiet re-run could not be made)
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
class DecayCheck:
    """Check 1 of H1 on one signal of one record.

    Attributes
    ----------
    signal : str  the trace column
    record : str  ``quiet`` (the quiet re-run) or ``record`` (the record itself)
    envelope_last, envelope_before : float
        Envelopes over the last ``window_s`` and the ``window_s`` before it [unit of signal].
    floor : float  below it an envelope passes [unit of signal]
    passed : bool  ``envelope_last < DECAY_RATIO * envelope_before or envelope_last <= floor``
    """

    signal: str
    record: str
    envelope_last: float
    envelope_before: float
    floor: float
    passed: bool

    def to_dict(self) -> dict:
        return {"signal": self.signal, "record": self.record,
                "envelope_last": self.envelope_last, "envelope_before": self.envelope_before,
                "floor": self.floor, "passed": self.passed}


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
    decay : tuple of DecayCheck
        Check 1 on each signal, of each record it read (the record, and the quiet re-run).
    """

    passed: bool
    problems: tuple[HealthProblem, ...] = ()
    saturated_share_pct: Mapping[str, float] = field(default_factory=dict)
    decay: tuple[DecayCheck, ...] = ()

    @property
    def reason(self) -> str:  # type: ignore[override]
        return "; ".join(f"{p.check} of {p.signal}: {p.reason}" for p in self.problems)


def envelope(t: np.ndarray, y: np.ndarray) -> float:
    """Half the peak-to-peak of ``y`` after removing its least-squares line in ``t``
    [unit of y] (:func:`hilqual.metrics.noise.detrended_peak_to_peak`; 0 for fewer than 3
    samples).

    A sinusoid of amplitude ``A`` and a period shorter than the window has an envelope of
    about ``A``; a ramp has none.
    """
    return 0.5 * detrended_peak_to_peak(t, y)


def _shown(value: float, display: tuple[float, str] | None) -> str:
    """A value in the reader's unit (``display`` = (factor, unit)) for a message."""
    if display is None:
        return f"{value:.4g}"
    return f"{value * display[0]:.4g} {display[1]}"


_RECORD_WORDS = {"quiet": "in the quiet re-run", "record": "in the record"}


def decay_check(t, y, *, last_change_s: float, floor: float, name: str, record: str = "record",
                window_s: float = 1.0, display: tuple[float, str] | None = None
                ) -> tuple[DecayCheck | None, HealthProblem | None]:
    """Check 1 of H1 on one signal: does every oscillation decay after the last change?

    Parameters
    ----------
    t, y : array  time [s], signal
    last_change_s : float
        Time of the last command change [s].
    floor : float
        A last window whose envelope is at most this passes [unit of y].
    name : str  the signal's name
    record : {"record", "quiet"}
        Which record ``y`` is: a failure in a quiet re-run is a ``limit_cycle``, in the
        record an ``oscillation``.
    window_s : float, default 1.0
        Length of the two compared windows at the end of the record [s].
    display : (factor, unit), optional
        How a reader's message shows the signal's values (e.g. Pa -> psi).

    Returns
    -------
    (check, problem)
        ``check`` is None when the record ends less than two windows after the last change
        (the check cannot be made: ``problem`` is then a ``record`` problem); ``problem`` is
        None when the check holds.
    """
    return _decay_check(_DecayWindows(np.asarray(t, dtype=float), window_s), y,
                        last_change_s=last_change_s, floor=floor, name=name, record=record,
                        display=display)


class _Detrend:
    """One window's times less their mean and that vector's squared norm, for
    :func:`hilqual.metrics.noise.detrended_peak_to_peak` of every signal on the window (the
    same sums in the same order, made once)."""

    def __init__(self, t: np.ndarray):
        self.size = t.size
        self.tc = t - t.mean()
        self.tc_tc = np.dot(self.tc, self.tc)

    def envelope(self, y: np.ndarray) -> float:
        """:func:`envelope` of ``y`` on this window."""
        if self.size < 3:
            return 0.0
        slope = float(np.dot(self.tc, y - y.mean()) / self.tc_tc)
        residual = y - slope * self.tc
        return 0.5 * float(residual.max() - residual.min())


class _DecayWindows:
    """The two windows of check 1 at the end of a record's times ``t`` (made once for every
    signal of the record)."""

    def __init__(self, t: np.ndarray, window_s: float):
        self.t, self.window_s = t, window_s
        self.end = float(t[-1])
        self.dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
        self.last = t > self.end - window_s
        self.before = (t > self.end - 2.0 * window_s) & ~self.last
        self._detrend: tuple[_Detrend, _Detrend] | None = None

    def envelopes(self, y: np.ndarray) -> tuple[float, float]:
        """(envelope over the last window, envelope over the one before) of ``y``."""
        if self._detrend is None:
            self._detrend = (_Detrend(self.t[self.last]), _Detrend(self.t[self.before]))
        last, before = self._detrend
        return last.envelope(y[self.last]), before.envelope(y[self.before])


def _decay_check(windows: _DecayWindows, y, *, last_change_s: float, floor: float, name: str,
                 record: str, display: tuple[float, str] | None
                 ) -> tuple[DecayCheck | None, HealthProblem | None]:
    end, window_s = windows.end, windows.window_s
    covered = end + windows.dt - last_change_s  # the last sample stands for one sample period
    if covered < 2.0 * window_s - 1e-6:
        return None, HealthProblem(
            "record", name, f"the record ends {covered:.3g} s after the last command change "
            f"({last_change_s:.3g} s): H1 needs {2 * window_s:g} s to see an oscillation decay",
            last_change_s, end)
    env_last, env_before = windows.envelopes(np.asarray(y, dtype=float))
    passed = env_last < DECAY_RATIO * env_before or env_last <= floor
    check = DecayCheck(name, record, env_last, env_before, floor, passed)
    if passed:
        return check, None
    kind = "limit_cycle" if record == "quiet" else "oscillation"
    return check, HealthProblem(
        kind, name,
        f"does not decay {_RECORD_WORDS.get(record, record)} after the last command change at "
        f"{last_change_s:.3g} s: envelope {_shown(env_last, display)} over the last "
        f"{window_s:g} s, {_shown(env_before, display)} over the {window_s:g} s before (needs < "
        f"{DECAY_RATIO:g}x, or at most {_shown(floor, display)})",
        end - 2.0 * window_s, end)


def decay_problem(t, y, *, last_change_s: float, floor: float, name: str,
                  record: str = "record", window_s: float = 1.0,
                  display: tuple[float, str] | None = None) -> HealthProblem | None:
    """The problem :func:`decay_check` finds (None when the check holds)."""
    return decay_check(t, y, last_change_s=last_change_s, floor=floor, name=name,
                       record=record, window_s=window_s, display=display)[1]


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
    runs = _runs(full_scale_samples(y, full_scale=full_scale, tolerance=tolerance))
    if not runs:
        return None
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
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
                  change_times: Sequence[float], record: str = "record",
                  window_s: float = 1.0, settle_s: float = 0.5,
                  max_saturated_share: float = 0.10, max_full_scale_s: float = 0.005,
                  display: Mapping[str, tuple[float, str]] | None = None) -> HealthMetrics:
    """Requirement H1 on a whole record.

    Parameters
    ----------
    t : array  time [s], strictly increasing
    oscillation : {name: (signal, floor)}
        Sensor signals checked for a decaying oscillation (check 1, with its floor in the
        signal's unit) and for NaN (check 4).
    torque : {name: (torque command [N*m], limit [N*m])}
        Checked for saturation (check 2) and NaN.
    full_scale : {name: (reading, full scale, tolerance)}
        Sensors checked for a clipped reading (check 3).
    change_times : sequence of float
        Times of the command changes [s] (valve command, port references, switches); the
        record's start counts as one.
    record : {"record", "quiet"}
        Which record this is (:func:`decay_check`).  A quiet re-run is given only
        ``oscillation`` signals: checks 2-4 read the record itself.
    display : {name: (factor, unit)}, optional
        How messages show a signal's values (thresholds and checks stay in its own unit).
    """
    display = display or {}
    t = np.asarray(t, dtype=float)
    changes = sorted({0.0, *[float(c) for c in change_times if c <= t[-1]]})
    problems: list[HealthProblem] = []
    shares: dict[str, float] = {}
    decay: list[DecayCheck] = []
    for name, (y, _) in {**oscillation, **{k: (v[0], None) for k, v in torque.items()}}.items():
        problem = nan_problem(t, y, name=name)
        if problem is not None:
            problems.append(problem)
    bad = {p.signal for p in problems}
    windows = _DecayWindows(t, window_s)
    for name, (y, floor) in oscillation.items():
        if name not in bad:
            check, problem = _decay_check(windows, np.asarray(y, float),
                                          last_change_s=changes[-1], floor=floor, name=name,
                                          record=record, display=display.get(name))
            decay += [check] if check else []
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
    return HealthMetrics(not problems, tuple(problems), shares, tuple(decay))


def with_quiet(record: HealthMetrics, quiet: HealthMetrics) -> HealthMetrics:
    """H1 of a record and the limit-cycle check of its quiet re-run, together: it holds when
    both hold (the quiet run's problems after the record's)."""
    problems = (*record.problems, *quiet.problems)
    return HealthMetrics(not problems, problems, record.saturated_share_pct,
                         (*record.decay, *quiet.decay))
