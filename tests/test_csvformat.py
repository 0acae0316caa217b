"""hilqual.csvformat: the bytes of ``numpy.savetxt(fmt="%.7g")``, value for value.

Identity is the only tolerance there is: a trace file must not change by one byte when its
writer does, so every case compares with numpy's own writer (or Python's ``%``).
"""

import io

import numpy as np
import pytest

from hilqual.csvformat import TIE_MARGIN, csv_bytes


def _savetxt(values: np.ndarray, header: str) -> bytes:
    handle = io.BytesIO()
    np.savetxt(handle, values, fmt="%.7g", delimiter=",", header=header, comments="")
    return handle.getvalue()


def _one(value: float) -> str:
    return csv_bytes(np.array([[value]]), "x")[2:-1].decode()


@pytest.mark.parametrize("value, text", [
    (0.0, "0"), (-0.0, "-0"), (float("nan"), "nan"), (float("inf"), "inf"),
    (float("-inf"), "-inf"), (1.0, "1"), (-2.5, "-2.5"), (0.001, "0.001"), (1e-4, "0.0001"),
    (1e-5, "1e-05"), (1234567.0, "1234567"), (12345678.0, "1.234568e+07"),
    (9999999.5, "1e+07"), (0.1 + 0.2, "0.3"), (3.14159265, "3.141593"), (1e100, "1e+100"),
    (-1.5e-300, "-1.5e-300"), (5e-324, "4.940656e-324"), (2068427.9999999998, "2068428"),
])
def test_known_values(value, text):
    assert _one(value) == text == "%.7g" % value


def test_ties_go_to_python_which_rounds_them_to_even():
    # 12345675 and 12345685 are exact ties at 7 digits: half to even, both up to ...8
    assert _one(12345675.0) == "1.234568e+07" == "%.7g" % 12345675.0
    assert _one(12345685.0) == "1.234568e+07" == "%.7g" % 12345685.0
    near = 1234567.5 * (1 + 0.1 * TIE_MARGIN / 1234567.5)
    assert _one(near) == "%.7g" % near


def test_powers_of_ten_and_their_neighbours():
    powers = 10.0 ** np.arange(-30, 31)
    values = np.concatenate([powers, np.nextafter(powers, 0), np.nextafter(powers, np.inf),
                             -powers]).reshape(-1, 4)
    assert csv_bytes(values, "a,b,c,d") == _savetxt(values, "a,b,c,d")


@pytest.mark.parametrize("make", [
    lambda rng: rng.standard_normal(40_000) * 10.0 ** rng.integers(-12, 12, 40_000),
    lambda rng: np.round(rng.standard_normal(40_000) * 1e4, 3) * 10.0 ** rng.integers(-8, 8, 40_000),
    lambda rng: (rng.integers(1, 10**8, 40_000) + 0.5) / 10.0 ** rng.integers(-3, 12, 40_000),
    lambda rng: rng.integers(0, 10**8, 40_000).astype(float),
    lambda rng: (rng.integers(0, 2**63, 40_000, dtype=np.int64)
                 * rng.choice([1, -1], 40_000)).view(np.float64),  # any bits: nan, subnormal
], ids=["normal", "short-decimals", "near-ties", "integers", "any-bits"])
def test_random_tables_are_byte_identical_to_savetxt(make):
    values = make(np.random.default_rng(14)).reshape(-1, 8)
    header = ",".join(f"c{j}" for j in range(8))
    assert csv_bytes(values, header) == _savetxt(values, header)


def test_a_table_without_rows_is_its_header():
    assert csv_bytes(np.empty((0, 3)), "a,b,c") == _savetxt(np.empty((0, 3)), "a,b,c")


def test_a_non_contiguous_table():
    values = np.random.default_rng(1).standard_normal((50, 6))[:, ::2]
    assert csv_bytes(values, "a,b,c") == _savetxt(values, "a,b,c")
