"""Frequency response from a chirp or multisine record, and the bandwidths read from it.

The response is the H1 estimate ``H1(f) = P_uy(f) / P_uu(f)`` (cross-spectrum over
input auto-spectrum, Welch averaging, :func:`scipy.signal.csd` /
:func:`scipy.signal.welch`), which is unbiased by noise on the output; the
magnitude-squared coherence ``|P_uy|^2 / (P_uu P_yy)`` says where it can be
trusted.  A bin is *valid* when it lies in ``[f_min, f_max]``, its coherence is
at least ``coherence_min`` and the input carries power there (``P_uu`` within
``input_floor_db`` of its maximum).

Bandwidths (on the valid bins only):

- **−90° bandwidth** (the thesis's definition): first frequency at which the
  unwrapped phase crosses −90°, interpolated linearly in frequency between the
  two bins that bracket it.  The phase is unwrapped over the valid bins and
  referred so that it lies in (−180°, 180°] at the lowest valid bin.  nan when
  the phase never reaches −90° (or starts below it).
- **−3 dB bandwidth**: first frequency at which the magnitude falls
  ``db_drop`` (3 dB, as :func:`control.bandwidth`) below the low-frequency
  gain, interpolated linearly in (log f, dB).  The low-frequency gain is the
  magnitude at the lowest valid frequency (or at ``low_frequency_hz``).
- **magnitude slope** [dB/decade]: least-squares slope of dB against
  ``log10 f`` over ``[2, 10]`` times the bandwidth, within the valid bins.

Non-uniformly sampled records are resampled onto their median sample period
(:func:`hilqual.metrics._validate.uniform`).  Before the Welch averaging each
signal loses its mean and is padded with half a segment of zeros at both ends
(see :func:`_pad`): on a 10 s chirp this takes the error of the lowest bins
from about 20 % to below 1 %.

The metrics read off a response together, and its low-order fit, are
:mod:`hilqual.metrics.chirp`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics.defaults import COHERENCE_MIN
from hilqual.metrics._validate import as_signal, as_time, sample_period, uniform

if TYPE_CHECKING:  # python-control is imported when an FRD or a transfer function is asked for
    import control

__all__ = [
    "FrequencyResponse",
    "frequency_response",
    "bandwidth_phase",
    "bandwidth_db",
    "magnitude_slope",
    "phase_crossing",
    "db_crossing",
    "SLOPE_BAND",
    "COHERENCE_MIN",
]

#: a Welch segment must span at least this many periods of the lowest frequency [1]
MIN_PERIODS = 3.0
#: default Welch segment as a share of the record [1]
SEGMENT_SHARE = 0.4
#: Welch overlap [1]: at 75 % the squared Hann windows sum to a constant, so a
#: chirp's frequencies weigh alike wherever they fall relative to the segments
#: (at 50 % the magnitude ripples by ±2 % on a 10 s chirp)
OVERLAP = 0.75
#: fewest samples in a Welch segment [1]
MIN_SEGMENT_SAMPLES = 16
#: slope band above the bandwidth, as multiples of it [1]
SLOPE_BAND = (2.0, 10.0)


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """An estimated frequency response.

    Attributes
    ----------
    frequency_hz : ndarray
        Bin frequencies [Hz] (the DC bin is dropped).
    response : ndarray of complex
        H1 estimate, output per input [output unit / input unit].
    coherence : ndarray
        Magnitude-squared coherence [1].
    valid : ndarray of bool
        Bins used for bandwidths and fits (see the module docstring).
    sample_rate_hz : float
        Sample rate of the analysed record [Hz].
    segment_s : float
        Welch segment length [s]; the bin spacing is ``1 / segment_s``.
    """

    frequency_hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray
    valid: np.ndarray
    sample_rate_hz: float
    segment_s: float

    @property
    def magnitude_db(self) -> np.ndarray:
        """Magnitude of the valid bins [dB]."""
        return 20.0 * np.log10(np.abs(self.response[self.valid]))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of the valid bins, unwrapped, in (−180, 180] at the lowest one [deg]."""
        phase = np.unwrap(np.angle(self.response[self.valid]))
        if phase.size:
            phase -= 2 * np.pi * np.ceil((phase[0] - np.pi) / (2 * np.pi))
        return np.degrees(phase)

    @property
    def valid_frequency_hz(self) -> np.ndarray:
        """Frequencies of the valid bins [Hz]."""
        return self.frequency_hz[self.valid]

    def to_frd(self) -> control.FrequencyResponseData:
        """The valid bins as a python-control FRD (frequencies in rad/s)."""
        import control

        return control.frd(self.response[self.valid], 2 * np.pi * self.valid_frequency_hz)


def frequency_response(
    t,
    u,
    y,
    *,
    segment_s: float | None = None,
    f_min_hz: float | None = None,
    f_max_hz: float | None = None,
    coherence_min: float = COHERENCE_MIN,
    input_floor_db: float = -40.0,
    window: str = "hann",
    input_name: str = "input",
    output_name: str = "output",
) -> FrequencyResponse:
    """H1 frequency-response estimate of ``y`` over ``u`` with Welch averaging.

    Parameters
    ----------
    t : array_like
        Time [s], strictly increasing.
    u, y : array_like
        Input and output [any units].
    segment_s : float, optional
        Welch segment [s], overlapping by ``OVERLAP``; default 40 % of the record,
        lengthened when needed to span ``MIN_PERIODS`` periods of
        ``f_min_hz``.
    f_min_hz, f_max_hz : float, optional
        Band of interest [Hz]; default from 3 bins up to Nyquist.
    coherence_min : float, default 0.8
        Lowest coherence of a valid bin [1].
    input_floor_db : float, default -40
        Lowest input power of a valid bin relative to its maximum [dB].
    window : str, default "hann"
        Welch window.

    Raises
    ------
    TraceError
        The record is too short for ``f_min_hz`` or for any estimate.
    """
    _cite()
    t = as_time(t)
    u = as_signal(u, t, input_name)
    y = as_signal(y, t, output_name)
    t, u, y = uniform(t, u, y)
    dt = sample_period(t)
    nperseg = _segment_samples(t.size, dt, segment_s, f_min_hz, output_name)
    u, y = _pad(u, nperseg), _pad(y, nperseg)
    f, h, coh, p_uu = _h1(u, y, dict(fs=1.0 / dt, window=window, nperseg=nperseg,
                                     noverlap=int(round(OVERLAP * nperseg))))
    power = p_uu > 0
    f_lo = MIN_PERIODS / (nperseg * dt) if f_min_hz is None else f_min_hz
    f_hi = np.inf if f_max_hz is None else f_max_hz
    floor = p_uu.max() * 10 ** (input_floor_db / 10)
    valid = (f >= f_lo * (1 - 1e-9)) & (f <= f_hi) & (coh >= coherence_min) & (p_uu >= floor)
    valid &= power
    return FrequencyResponse(f, h, coh, valid, 1.0 / dt, nperseg * dt)


def _cite() -> None:
    from hilqual import citations

    citations.register("Welch1967")  # Welch-averaged H1 estimate (Bendat & Piersol)
    citations.register("Bendat2010")


def _h1(u: np.ndarray, y: np.ndarray, welch: dict):
    """Bins (DC dropped), H1 = P_uy / P_uu, coherence |P_uy|² / (P_uu P_yy), and P_uu."""
    import scipy.signal  # here: importing it costs a process about a second

    f, p_uu = scipy.signal.welch(u, **welch)
    _, p_yy = scipy.signal.welch(y, **welch)
    _, p_uy = scipy.signal.csd(u, y, **welch)
    f, p_uu, p_yy, p_uy = f[1:], p_uu[1:], p_yy[1:], p_uy[1:]
    h = np.divide(p_uy, p_uu, out=np.zeros_like(p_uy), where=p_uu > 0)
    denom = p_uu * p_yy
    coh = np.divide(np.abs(p_uy) ** 2, denom, out=np.zeros_like(p_uu), where=denom > 0)
    return f, h, coh, p_uu


def _pad(x: np.ndarray, nperseg: int) -> np.ndarray:
    """``x`` less its mean, with half a segment of zeros at each end.

    The first and last Welch segments are then centred on the ends of the
    record, so the frequencies a chirp visits only there (its lowest and
    highest) weigh like the others; without it the window all but hides them.
    """
    return np.pad(x - x.mean(), nperseg // 2)


def _segment_samples(n: int, dt: float, segment_s, f_min_hz, name: str) -> int:
    record_s = n * dt
    need_s = 0.0 if f_min_hz is None else MIN_PERIODS / f_min_hz
    if record_s < need_s:
        raise TraceError(
            f"record of {record_s:g} s is too short for the lowest frequency {f_min_hz:g} Hz: "
            f"it needs at least {MIN_PERIODS:g} periods ({need_s:g} s)", key=name)
    seg = SEGMENT_SHARE * record_s if segment_s is None else segment_s
    if segment_s is not None and seg < need_s:
        raise TraceError(
            f"Welch segment of {seg:g} s is too short for the lowest frequency {f_min_hz:g} Hz "
            f"(needs {need_s:g} s)", key=name)
    nperseg = min(n, int(round(max(seg, need_s) / dt)))
    if nperseg < MIN_SEGMENT_SAMPLES:
        raise TraceError(f"record of {n} samples is too short for a spectral estimate "
                         f"(a segment needs {MIN_SEGMENT_SAMPLES})", key=name)
    return nperseg


def phase_crossing(fr: FrequencyResponse, phase_deg: float) -> tuple[float, str | None]:
    f, ph = fr.valid_frequency_hz, fr.phase_deg
    if f.size < 2:
        return float("nan"), "fewer than 2 valid frequency bins (low coherence or no input)"
    if ph[0] <= phase_deg:
        return float("nan"), (f"phase is already {ph[0]:.1f}° (below {phase_deg:g}°) at the "
                              f"lowest valid frequency {f[0]:g} Hz")
    below = np.flatnonzero(ph <= phase_deg)
    if below.size == 0:
        return float("nan"), (f"phase never reaches {phase_deg:g}° up to {f[-1]:g} Hz "
                              f"(lowest {ph.min():.1f}°)")
    k = int(below[0])
    frac = (phase_deg - ph[k - 1]) / (ph[k] - ph[k - 1])
    return float(f[k - 1] + frac * (f[k] - f[k - 1])), None


def bandwidth_phase(fr: FrequencyResponse, phase_deg: float = -90.0) -> float:
    """First frequency [Hz] at which the unwrapped phase crosses ``phase_deg`` [deg].

    nan when it never does (see the module docstring for the unwrapping).
    """
    return phase_crossing(fr, phase_deg)[0]


def _low_gain(fr: FrequencyResponse, low_frequency_hz) -> float:
    f, mag = fr.valid_frequency_hz, np.abs(fr.response[fr.valid])
    if low_frequency_hz is None:
        return float(mag[0])
    return float(np.interp(np.log(low_frequency_hz), np.log(f), mag))


def db_crossing(fr, db_drop, low_frequency_hz) -> tuple[float, float, str | None]:
    f = fr.valid_frequency_hz
    if f.size < 2:
        return float("nan"), float("nan"), "fewer than 2 valid frequency bins"
    gain = _low_gain(fr, low_frequency_hz)
    level = 20 * np.log10(gain) + db_drop
    mag = fr.magnitude_db
    start = 0 if low_frequency_hz is None else int(np.searchsorted(f, low_frequency_hz))
    below = np.flatnonzero(mag[start:] < level) + start
    if below.size == 0:
        return float("nan"), gain, f"magnitude stays within {db_drop:g} dB up to {f[-1]:g} Hz"
    k = int(below[0])
    if k == 0:
        return float("nan"), gain, "magnitude is already below the level at the lowest bin"
    lf = np.log10(f[k - 1 : k + 1])
    frac = (level - mag[k - 1]) / (mag[k] - mag[k - 1])
    return float(10 ** (lf[0] + frac * (lf[1] - lf[0]))), gain, None


def bandwidth_db(fr: FrequencyResponse, db_drop: float = -3.0,
                 low_frequency_hz: float | None = None) -> float:
    """First frequency [Hz] at which the magnitude falls ``db_drop`` [dB] below the
    low-frequency gain.

    The gain is read at ``low_frequency_hz`` [Hz] (default: the lowest valid
    bin).  nan when the magnitude never falls that far.
    """
    return db_crossing(fr, db_drop, low_frequency_hz)[0]


def magnitude_slope(fr: FrequencyResponse, f_from_hz: float, f_to_hz: float) -> float:
    """Least-squares magnitude slope [dB/decade] over the valid bins in ``[f_from_hz, f_to_hz]``.

    nan when fewer than 3 valid bins fall in the band.
    """
    f = fr.valid_frequency_hz
    sel = (f >= f_from_hz) & (f <= f_to_hz)
    if np.count_nonzero(sel) < 3:
        return float("nan")
    slope, _ = np.polyfit(np.log10(f[sel]), fr.magnitude_db[sel], 1)
    return float(slope)
