"""Speed of the metrics on a 20 s, 1 kHz chirp record.

Prints ``name: value`` lines (milliseconds, best of several runs)::

    python benchmarks/bench_metrics.py

``all_metrics_20s_chirp_ms`` (must stay below 50 ms) is the frequency response,
bandwidths, slope and second-order + delay fit, the effort at the −90°
frequency, the noise share and the tracking comparison with alignment, all
on the same 20 000-sample record.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.signal

from hilqual.metrics import (
    ChirpSchedule,
    chirp_metrics,
    compare_traces,
    effort_at_frequency,
    noise_share,
    step_metrics,
    tracking_error,
)

DT = 1e-3
DURATION = 20.0
AVAILABLE_TORQUE = 19.5  # [N·m]


def _record():
    t = np.arange(0.0, DURATION, DT)
    u = scipy.signal.chirp(t, 0.5, DURATION, 50.0, phi=-90)
    wn, zeta = 2 * np.pi * 11.0, 0.6
    plant = scipy.signal.lti([wn**2], [1.0, 2 * zeta * wn, wn**2]).to_ss()
    disc = scipy.signal.cont2discrete((plant.A, plant.B, plant.C, plant.D), DT, method="foh")
    y = np.asarray(scipy.signal.dlsim(disc, u)[1]).ravel()
    y = np.concatenate([np.zeros(9), y[:-9]])  # 9 ms delay
    rng = np.random.default_rng(0)
    y += 0.01 * rng.standard_normal(y.size)
    torque = 5.0 * np.gradient(y, t) / 100 + 0.05 * rng.standard_normal(y.size)
    return t, u, y, torque


def _all_metrics(t, u, y, torque, chirp):
    freq = chirp_metrics(t, u, y, fit=True)
    f90 = freq.bandwidth_90deg_hz
    effort_at_frequency(t, torque, AVAILABLE_TORQUE, chirp, f90)
    noise_share(t, torque, AVAILABLE_TORQUE, window=(0.0, 1.0))
    tracking_error(t, u, y)
    compare_traces(t, u, t, y, max_shift_s=0.05)
    return freq


def _best_ms(fun, repeats=15):
    fun()  # warm up
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fun()
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


def main() -> None:
    t, u, y, torque = _record()
    chirp = ChirpSchedule(0.5, 50.0, 0.0, DURATION)
    step_t = np.arange(0.0, DURATION, DT)
    step_y = np.where(step_t > 1.0, 1 - np.exp(-(step_t - 1.0) / 0.02), 0.0)
    figures = {
        "all_metrics_20s_chirp_ms": _best_ms(lambda: _all_metrics(t, u, y, torque, chirp)),
        "frequency_response_20s_chirp_ms": _best_ms(lambda: chirp_metrics(t, u, y)),
        "second_order_fit_20s_chirp_ms": _best_ms(lambda: chirp_metrics(t, u, y, fit=True)),
        "compare_traces_20s_ms": _best_ms(lambda: compare_traces(t, u, t, y, max_shift_s=0.05)),
        "step_metrics_20s_ms": _best_ms(lambda: step_metrics(step_t, step_y, t_step=1.0)),
    }
    for name, value in figures.items():
        print(f"{name}: {value:.1f}")


if __name__ == "__main__":
    main()
