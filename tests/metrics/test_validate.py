"""Input checks: NaN, repeated or decreasing time, lengths, named columns."""

from __future__ import annotations

import numpy as np
import pytest

from hilqual.errors import InputError, TraceError
from hilqual.metrics._validate import as_signal, as_time, is_uniform, uniform, window_mask


def test_good_time_passes():
    t = as_time(np.arange(5) * 1e-3)
    assert t.dtype == float and t.ndim == 1


def test_column_vector_is_flattened():
    assert as_time(np.arange(5.0).reshape(-1, 1)).shape == (5,)


@pytest.mark.parametrize("bad, match", [
    ([0.0, 1.0, 1.0, 2.0], "time is repeated at sample 2"),
    ([0.0, 1.0, 0.5, 2.0], "time is decreasing \\(not monotonic\\) at sample 2"),
    ([0.0, np.nan, 2.0], "non-finite"),
    ([0.0], "at least 2 samples"),
    (np.zeros((3, 2)), "one-dimensional"),
    (["a", "b"], "not numeric"),
])
def test_bad_time_names_the_column(bad, match):
    with pytest.raises(TraceError, match=f"key 'time_s'.*{match}"):
        as_time(bad)


def test_errors_are_input_errors():
    # the command line turns InputError into exit code 2
    with pytest.raises(InputError):
        as_time([1.0, 0.0], name="t")


def test_signal_checks():
    t = as_time(np.arange(4.0))
    with pytest.raises(TraceError, match="key 'pressure_a_pa'.*3 samples but time has 4"):
        as_signal([1.0, 2.0, 3.0], t, "pressure_a_pa")
    with pytest.raises(TraceError, match="key 'pressure_a_pa'.*1 non-finite.*sample 2"):
        as_signal([1.0, 2.0, np.inf, 3.0], t, "pressure_a_pa")


def test_uniform_resampling():
    t = np.array([0.0, 1.0, 2.1, 3.0, 4.0])
    y = 2 * t
    assert not is_uniform(t)
    tu, yu = uniform(t, y)
    np.testing.assert_allclose(np.diff(tu), 1.0)
    np.testing.assert_allclose(yu, 2 * tu)  # linear interpolation is exact on a line
    same = np.arange(5.0)
    assert uniform(same, y)[0] is same


def test_window_mask():
    t = np.arange(10.0)
    assert np.count_nonzero(window_mask(t, (2.0, 4.0))) == 3
    assert window_mask(t, None).all()
    with pytest.raises(TraceError, match="key 'window'"):
        window_mask(t, (20.0, None))


def _read_only(values) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.flags.writeable = False
    return array


def test_a_read_only_array_of_its_own_is_checked_once(monkeypatch):
    """The trace columns every metric of a run reads: their checks are made at the first
    use; a writeable array or a view is checked at every use."""
    from hilqual.metrics import _validate

    calls = []
    real = _validate._check_finite
    monkeypatch.setattr(_validate, "_check_finite",
                        lambda x, name: (calls.append(name), real(x, name)))
    t, y = _read_only(np.arange(6) * 1e-3), _read_only(np.ones(6))
    for _ in range(3):
        assert as_time(t) is t and as_signal(y, t, "y") is y
    assert calls == ["time_s", "y"]
    writeable = np.ones(6)
    view = t[:]
    for _ in range(2):
        as_signal(writeable, t, "w")
        as_time(view)
    assert calls == ["time_s", "y", "w", "time_s", "w", "time_s"]


def test_a_read_only_array_that_fails_fails_at_every_use():
    t = _read_only([0.0, 1.0, 1.0])
    y = _read_only([0.0, np.nan, 1.0])
    for _ in range(2):
        with pytest.raises(TraceError, match="repeated"):
            as_time(t)
        with pytest.raises(TraceError, match="non-finite"):
            as_signal(y, _read_only([0.0, 1.0, 2.0]), "y")
    with pytest.raises(TraceError, match="at least 5 samples"):
        as_time(_read_only([0.0, 1.0, 2.0]), min_samples=5)


def test_a_checked_array_is_forgotten_when_it_goes():
    from hilqual.metrics import _validate

    t = _read_only(np.arange(4.0))
    as_time(t)
    key = id(t)
    assert key in _validate._PASSED
    del t
    assert key not in _validate._PASSED
