"""Dominant frequency and damping of a decaying transient (thesis: boom stop).

Method:

1. the final value is the mean of the last ``final_window_s`` of the window
   (default its last 10 %); ``x = y - final``;
2. the free decay starts at the last sample whose ``|x|`` is within
   ``noise_sigmas`` noise standard deviations of the largest (the end of a
   plateau, or the largest peak); the noise is ``std(diff(y)) / sqrt(2)`` over
   the final window, which ignores a slow residual oscillation;
3. extrema of ``x`` larger than ``max(noise_sigmas * noise, min_amplitude * |x_start|)``
   are taken, alternating in sign;
4. *peak estimate*: damped frequency ``f_d = 1 / (2 * median half-period)``;
   decay rate ``σ`` from the least-squares slope of ``ln|x|`` at the extrema
   (the logarithmic decrement ``δ = σ / f_d``);
5. *fit*: ``x(t) = A exp(-σ τ) cos(2π f_d τ + φ) + c`` fitted by least squares from
   the start of the decay to half a period after the last extremum, started
   from the peak estimate.

``frequency_hz`` is the damped (observed) frequency ``f_d``; the damping ratio is
``ζ = σ / sqrt(σ² + (2π f_d)²)``; ``natural_frequency_hz = f_d / sqrt(1 - ζ²)``.
Fewer than 3 extrema above the threshold (no oscillation, or an overdamped
response) gives nan with the reason; so does a fit whose frequency leaves the extrema's
(outside a factor :data:`FIT_AGREEMENT` of the peak estimate: the decay is not one damped
sinusoid -- e.g. a pressure spike into cavitation whose fast exponential the fit takes for
a 0.01 Hz "oscillation" with zeta 1).  Sampling may be non-uniform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hilqual.metrics._common import MetricResult, metric
from hilqual.metrics._validate import as_signal, as_time, window_mask

__all__ = ["OscillationMetrics", "oscillation_metrics"]

#: default share of the window averaged for the final value [1]
FINAL_WINDOW_SHARE = 0.1
#: the fitted damped frequency must lie within this factor of the extrema's [1] (a clean
#: ring agrees within a few %; the extrema's own half-period jitter is far below 2x)
FIT_AGREEMENT = 2.0


@dataclass(frozen=True)
class OscillationMetrics(MetricResult):
    """Frequency and damping of a decaying oscillation (see the module docstring).

    Attributes
    ----------
    frequency_hz : float
        Damped frequency from the fit [Hz].
    damping_ratio : float
        Damping ratio from the fit [1].
    natural_frequency_hz : float
        Undamped natural frequency ``f_d / sqrt(1 - ζ²)`` [Hz].
    log_decrement : float
        Logarithmic decrement per period ``σ / f_d`` [1].
    peaks_frequency_hz, peaks_damping_ratio : float
        The same from the extrema alone (step 4) [Hz], [1].
    n_extrema : int
        Extrema used.
    t_start_s : float
        Start of the free decay [s].
    final_value : float
        Level the oscillation decays to [signal units].
    fit_error : float
        RMS residual of the fit over the initial amplitude ``|A|`` [1].
    """

    frequency_hz: float = metric("Hz")
    damping_ratio: float = metric("1")
    natural_frequency_hz: float = metric("Hz")
    log_decrement: float = metric("1")
    peaks_frequency_hz: float
    peaks_damping_ratio: float
    n_extrema: int
    t_start_s: float
    final_value: float
    fit_error: float


def oscillation_metrics(t, y, *, window=None, final_window_s: float | None = None,
                        noise_sigmas: float = 5.0, min_amplitude: float = 0.02,
                        name: str = "output") -> OscillationMetrics:
    """Dominant frequency and damping ratio of the decaying oscillation in ``y``.

    Parameters
    ----------
    t, y : array_like
        Time [s] and signal [any unit].
    window : (float or None, float or None), optional
        ``(start_s, end_s)`` to analyse; default the whole record.
    final_window_s : float, optional
        Length of the window giving the final value and the noise [s].
    noise_sigmas : float, default 5
        Extrema must exceed this many noise standard deviations [1].
    min_amplitude : float, default 0.02
        ... and this fraction of the initial amplitude [1].
    """
    t = as_time(t)
    y = as_signal(y, t, name)
    sel = window_mask(t, window)
    t, y = t[sel], y[sel]
    if final_window_s is None:
        final_window_s = FINAL_WINDOW_SHARE * (t[-1] - t[0])
    fin = t >= t[-1] - final_window_s
    final = float(np.mean(y[fin]))
    noise = _noise_std(y[fin])
    x = y - final
    a = _decay_start(np.abs(x), noise_sigmas * noise)
    t, x = t[a:], x[a:]
    threshold = max(noise_sigmas * noise, min_amplitude * abs(x[0]))
    idx = _alternating_extrema(x, threshold)
    if idx.size < 3:
        return _not_oscillating(t[0], final, idx.size, threshold)
    fd, sigma = _peak_estimate(t[idx], x[idx])
    fit = _fit(t, x, idx, fd, sigma)
    if not fd / FIT_AGREEMENT <= fit[0] <= fd * FIT_AGREEMENT:
        return _not_one_sinusoid(fit, fd, idx.size, t[0], final)
    return _result(fit, fd, sigma, idx.size, t[0], final)


def _noise_std(y_final: np.ndarray) -> float:
    """Noise standard deviation from first differences, ``std(diff) / sqrt(2)``.

    Differencing removes a slow residual oscillation, which a plain standard
    deviation would count as noise.
    """
    if y_final.size < 3:
        return 0.0
    return float(np.std(np.diff(y_final), ddof=1) / np.sqrt(2.0))


def _decay_start(dev: np.ndarray, tolerance: float) -> int:
    """Last sample within ``tolerance`` of the largest deviation: the end of a
    plateau, or the largest peak of a transient."""
    return int(np.flatnonzero(dev >= dev.max() - tolerance)[-1])


def local_maxima(x: np.ndarray, height: float) -> np.ndarray:
    """Indices of the local maxima of ``x`` at least ``height``: those of
    ``scipy.signal.find_peaks(x, height=height)``, found with array operations (importing
    scipy.signal costs a process about a second).

    A maximum is a sample, or a run of equal samples (a plateau, its middle sample rounded
    down), with a lower neighbour on each side; the first and last samples are none.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.size < 3:
        return np.empty(0, dtype=np.intp)
    starts = np.flatnonzero(np.r_[True, x[1:] != x[:-1]])   # runs of equal samples
    ends = np.r_[starts[1:] - 1, x.size - 1]
    value = x[starts]
    inner = np.arange(1, starts.size - 1)
    peak = inner[(value[inner - 1] < value[inner]) & (value[inner + 1] < value[inner])]
    middle = ((starts[peak] + ends[peak]) // 2).astype(np.intp)
    return middle[x[middle] >= height]


def _alternating_extrema(x: np.ndarray, threshold: float) -> np.ndarray:
    """Indices of extrema beyond ``±threshold``, reduced to alternate in sign."""
    maxima = local_maxima(x, threshold)
    minima = local_maxima(-x, threshold)
    cand = np.concatenate([[0] if abs(x[0]) > threshold else [], maxima, minima]).astype(int)
    cand = np.unique(cand)
    if cand.size == 0:
        return cand
    # of each run of candidates of one sign, the first of the largest magnitude
    value = x[cand]
    sign, size = np.sign(value), np.abs(value)
    run = np.cumsum(np.r_[True, sign[1:] != sign[:-1]]) - 1
    largest = np.maximum.reduceat(size, np.flatnonzero(np.r_[True, np.diff(run) != 0]))
    at = np.flatnonzero(size == largest[run])
    return cand[at[np.r_[True, run[at][1:] != run[at][:-1]]]].astype(int)


def _peak_estimate(t_ext: np.ndarray, x_ext: np.ndarray) -> tuple[float, float]:
    """Damped frequency [Hz] and decay rate σ [1/s] from the extrema."""
    fd = 0.5 / float(np.median(np.diff(t_ext)))
    slope, _ = np.polyfit(t_ext, np.log(np.abs(x_ext)), 1)
    return fd, max(-float(slope), 0.0)


class _DampedSine:
    """The fit's residual ``amp exp(-rate tau) cos(2 pi freq tau + phase) + offset - xs`` and
    its Jacobian.

    The Jacobian is the one least_squares' default ``jac="2-point"`` computes, to the bit --
    the same steps ``h = sqrt(eps) sign(p) max(1, |p|)``, the same residual at each stepped
    point, ``(r(p + h_i e_i) - r(p)) / ((p_i + h_i) - p_i)`` -- but each stepped residual is
    made from the pieces of ``r(p)`` that its step leaves unchanged, with the same operations
    in the same order: a step in the amplitude or the offset needs neither exp nor cos, one in
    the rate no cos, one in the frequency or the phase no exp.
    """

    def __init__(self, tau: np.ndarray, xs: np.ndarray):
        self.tau, self.xs = tau, xs
        self._at: bytes | None = None
        self._pieces: tuple = ()

    def _decay(self, amp, rate):
        raw = np.exp(np.multiply(-rate, self.tau))
        return raw, np.multiply(amp, raw)

    def _wave(self, freq, phase):
        arg = np.multiply(2 * np.pi * freq, self.tau)
        return arg, np.cos(np.add(arg, phase))

    def _finish(self, product, offset):
        out = product + offset
        out -= self.xs
        return out

    def _at_point(self, p: np.ndarray) -> tuple:
        """(raw decay, decay, phase argument, wave, decay * wave, residual) at ``p``."""
        key = np.asarray(p, dtype=float).tobytes()
        if key != self._at:
            amp, rate, freq, phase, offset = p
            raw, decay = self._decay(amp, rate)
            arg, wave = self._wave(freq, phase)
            product = decay * wave
            self._pieces = (raw, decay, arg, wave, product, self._finish(product, offset))
            self._at = key
        return self._pieces

    def residual(self, p: np.ndarray) -> np.ndarray:
        return self._at_point(p)[-1].copy()

    def _stepped(self, i: int, q: np.ndarray, pieces: tuple) -> np.ndarray:
        """The residual at ``q``, ``p`` stepped in parameter ``i`` only."""
        raw, decay, arg, wave, product, _ = pieces
        amp, rate, freq, phase, offset = q
        if i == 0:
            product = np.multiply(amp, raw) * wave
        elif i == 1:
            product = self._decay(amp, rate)[1] * wave
        elif i == 2:
            product = decay * self._wave(freq, phase)[1]
        elif i == 3:
            product = decay * np.cos(np.add(arg, phase))
        return self._finish(product, offset)

    def jacobian(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        pieces = self._at_point(p)
        f0 = pieces[-1]
        sign = (p >= 0).astype(float) * 2 - 1
        h = np.finfo(np.float64).eps ** 0.5 * sign * np.maximum(1.0, np.abs(p))
        rows = np.empty((p.size, f0.size))
        for i in range(p.size):
            q = np.copy(p)
            q[i] = p[i] + h[i]
            rows[i] = (self._stepped(i, q, pieces) - f0) / ((p[i] + h[i]) - p[i])
        return rows.T


def _fit(t, x, idx, fd, sigma):
    """Least-squares damped sinusoid; returns ``(fd, sigma, amplitude, rms residual)``."""
    half_period = int(round((idx[-1] - idx[0]) / (idx.size - 1)))
    end = min(x.size, int(idx[-1]) + half_period + 1)
    model = _DampedSine(t[:end] - t[0], x[:end])

    from scipy.optimize import least_squares

    start = (float(x[0]), sigma, fd, 0.0, 0.0)
    sol = least_squares(model.residual, start, jac=model.jacobian,
                        x_scale=(abs(x[0]), max(sigma, fd * 0.01), fd, 1.0, abs(x[0])))
    amp, rate, freq, _, _ = sol.x
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    return float(abs(freq)), float(rate), float(abs(amp)), rms


def _zeta(fd: float, sigma: float) -> float:
    return sigma / np.hypot(sigma, 2 * np.pi * fd)


def _result(fit, fd_p, sigma_p, n, t0, final) -> OscillationMetrics:
    fd, sigma, amp, rms = fit
    zeta = _zeta(fd, sigma)
    return OscillationMetrics(
        frequency_hz=fd, damping_ratio=float(zeta),
        natural_frequency_hz=float(fd / np.sqrt(1 - zeta**2)), log_decrement=sigma / fd,
        peaks_frequency_hz=fd_p, peaks_damping_ratio=float(_zeta(fd_p, sigma_p)),
        n_extrema=n, t_start_s=float(t0), final_value=final, fit_error=rms / amp,
    )


def _not_oscillating(t0, final, n, threshold) -> OscillationMetrics:
    nan = float("nan")
    why = (f"only {n} extrema beyond the threshold {threshold:.3g} (noise or 2 % of the "
           "initial amplitude): no decaying oscillation (overdamped or too noisy)")
    return OscillationMetrics(nan, nan, nan, nan, nan, nan, n, float(t0), final, nan, reasons={
        k: why for k in ("frequency_hz", "damping_ratio", "natural_frequency_hz",
                         "log_decrement")})


def _not_one_sinusoid(fit, fd_peaks, n, t0, final) -> OscillationMetrics:
    nan = float("nan")
    why = (f"the decay is not one damped sinusoid: the fit's frequency {fit[0]:.3g} Hz is not "
           f"within {FIT_AGREEMENT:g}x of the {n} extrema's {fd_peaks:.3g} Hz")
    return OscillationMetrics(nan, nan, nan, nan, fd_peaks, nan, n, float(t0), final, nan, reasons={
        k: why for k in ("frequency_hz", "damping_ratio", "natural_frequency_hz",
                         "log_decrement")})
