"""The reference figures file: every reference row (R1–R16, P1–P6, Z1–Z4, S1–S4, F1, C1–C5,
B1–B6, K1–K4) present, quoted, banded, valid.

The project must not depend on the thesis text at run time or in tests, so the checks are
against the data itself (ids, the thesis's figures and pages written out below, quotes
non-empty and containing the number they support).  Set HILQUAL_THESIS_TEXT to the thesis
text file to also check that each quote occurs verbatim (line breaks and page-number lines
removed).
"""

import os
import re
from pathlib import Path

import pytest

from hilqual.errors import CatalogueError
from hilqual.qualify.criteria import Approx, Between, LessThanReference, GreaterThanReference, Trend
from hilqual.qualify.figures import FIGURES_FILE, load_figures, metric_unit

REFERENCE_IDS = (
    [f"R{n}" for n in range(1, 17)] + [f"P{n}" for n in range(1, 7)]
    + [f"Z{n}" for n in range(1, 5)] + [f"S{n}" for n in range(1, 5)] + ["F1"]
    + [f"C{n}" for n in range(1, 6)] + [f"B{n}" for n in range(1, 7)]
    + [f"K{n}" for n in range(1, 5)]
)

# The thesis's figure and page of each row (None: its list of figures gives no page).
LISTED_FIGURES = {
    "P1": ("Fig. 14", 31), "P2": ("Fig. 15", 32), "P3": ("Fig. 23", 42), "P4": ("Fig. 22", 41),
    "P5": ("Fig. 24", 44), "P6": ("Fig. 25", None), "Z1": ("Fig. 26", 47),
    "Z2": ("Fig. 27", 48), "Z3": ("Fig. 28", 49), "Z4": ("Fig. 31", 52),
    "S1": ("Fig. 34", 55), "S2": ("Fig. 35", 56), "S3": ("Fig. 36", 57), "S4": ("Fig. 37", None),
    "F1": ("Fig. 40", 63), "C1": ("Fig. 44", 69), "C2": ("Fig. 45", 71), "C3": ("Fig. 48", 75),
    "C4": ("Fig. 49", 76), "C5": ("Fig. 50", 77), "B1": ("Fig. 54", 81), "B2": ("Fig. 56", 83),
    "B3": ("Fig. 57", None), "B4": ("Fig. 58", None), "B5": ("Fig. 59", None),
    "B6": ("Fig. 61", 92),
}

# A number each row's quotes must contain (the figure the row is about).
KEY_NUMBERS = {
    "R1": "19.5", "R2": ".58", "R3": "7.53", "R4": "4 ms", "R5": "9ms", "R7": "1600",
    "R8": "90%", "R9": "24 and 75 Hz", "R10": "40Hz", "R11": ".005", "R12": "1.37",
    "R13": "20%", "R14": "5.5", "R15": "43 degrees C", "R16": "150 -300 psi",
    "P1": "400 ms", "P2": "100 ms", "P3": "250-350 ms", "P4": "6 Hz", "P6": "1 GPM",
    "Z2": "300 ms", "Z3": "1400 psi", "S1": "11 Hz", "S2": "60%", "S3": "40 ms", "S4": "9ms",
    "F1": "50 ms", "C1": "25%", "C2": "70,000", "C3": "zero psi", "C4": "1000 lb",
    "C5": "-2700", "B4": "1500 psi", "B5": "2900 psi", "B6": "4.7Hz", "K1": "80Hz",
    "K2": "5%", "K3": "10", "K4": ".00049",
}


@pytest.fixture(scope="module")
def table():
    return load_figures()


def test_every_reference_row_is_present(table):
    missing = [i for i in REFERENCE_IDS if i not in table]
    assert not missing
    assert len(set(table)) == len(table)


@pytest.mark.parametrize("row_id", sorted(LISTED_FIGURES))
def test_figure_and_page_as_listed(table, row_id):
    figure, page = LISTED_FIGURES[row_id]
    assert (table[row_id].figure, table[row_id].page) == (figure, page)


@pytest.mark.parametrize("row_id", sorted(KEY_NUMBERS))
def test_quotes_carry_the_number(table, row_id):
    quotes = table[row_id].quote
    assert all(q.strip() == q and len(q) > 15 for q in quotes)
    assert any(KEY_NUMBERS[row_id] in q for q in quotes)


def test_kinds(table):
    assert {table[i].kind for i in ("K1", "K2", "K4")} == {"context"}
    assert table["K3"].kind == "requirement"
    assert table["K3"].check[0].band.low == 10.0 and table["K3"].check[0].metric == "bandwidth_90deg_hz"
    assert all(table[i].kind == "fidelity" for i in REFERENCE_IDS if i[0] in "RPZSFCB")
    requirement_rows = [r.id for r in table.rows if r.kind == "requirement"]
    assert set(requirement_rows) >= {"K3", "Q1", "Q2"}


def test_quantitative_rows_have_checks_with_reasons(table):
    for row in table.rows:
        if row.kind != "context" and not row.health:  # H1 is checked on whole records
            assert row.check, row.id
        for check in row.check:
            assert check.reason.strip(), (row.id, check.metric)
            metric_unit(check.metric)
            assert check.regression.direction in {"higher_is_better", "lower_is_better",
                                                  "two_sided"}


def test_about_is_never_an_equality(table):
    for row in table.rows:
        for check in row.check:
            if isinstance(check.band, Approx):
                low, high = check.band.interval()
                assert low < high, (row.id, check.metric)


def test_failures_are_checked_as_reproduced(table):
    """C1, C2: the thesis's flow-to-pressure scheme failed; the check is the failure, and where
    the thesis gives a number (C1: "nearly 25%") the band is two-sided around it."""
    c1 = table["C1"].checks_for("torque_noise_share_pct")[0]
    assert c1.band.interval() == pytest.approx((17.5, 32.5))
    c2 = [c for c in table["C2"].checks_for("torque_noise_share_pct")]
    assert any(getattr(c.band, "low", None) == 60.0 for c in c2)
    assert "failure reproduced" in c2[0].reason
    for row_id in ("C1", "C2"):
        assert "not qualified" in table[row_id].note or "failure" in table[row_id].note


def test_thesis_values(table):
    s1 = table["S1"].check[0].band
    assert isinstance(s1, Approx) and s1.value == 11.0
    assert table["P3"].checks_for("settling_time_up_s")[0].band == Between(0.25, 0.35)
    b6 = table["B6"].checks_for("frequency_hz")
    assert isinstance(b6[0].band, Trend) and b6[0].band.direction == "decreasing"
    assert [c.at.si_value() for c in b6[1:]] == [250.0, 100.0]
    assert isinstance(table["C4"].check[0].band, LessThanReference)
    assert isinstance(table["C5"].check[0].band, GreaterThanReference)
    assert table["C5"].check[0].band.factor == 1.5


def test_header_cites_the_thesis():
    header = FIGURES_FILE.read_text(encoding="utf-8").split("schema = 1")[0]
    for words in ("Driscoll", "Georgia Institute of Technology", "2005", "BANDS ARE OURS"):
        assert words in header


@pytest.mark.skipif(not os.environ.get("HILQUAL_THESIS_TEXT"),
                    reason="set HILQUAL_THESIS_TEXT to the thesis text to check quotes verbatim")
def test_quotes_verbatim_in_thesis(table):
    text = Path(os.environ["HILQUAL_THESIS_TEXT"]).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not re.fullmatch(r"\s*\d{1,3}\s*", line)]
    body = re.sub(r"\s+", " ", " ".join(lines))
    missing = [(r.id, q) for r in table.rows for q in r.quote
               if re.sub(r"\s+", " ", q) not in body]
    assert not missing


ROW = '''schema = 1
[[row]]
id = "S1"
figure = "Fig. 34"
page = 55
kind = "fidelity"
summary = "speed chirp"
quote = "A bandwidth (-90 deg. def.) of about 11 Hz is shown."
[[row.check]]
metric = "bandwidth_90deg_hz"
band = { approx = 11.0, tolerance = 0.25 }
reason = "thesis says 'about': ±25 %"
regression = { tolerance = 0.1, direction = "higher_is_better" }
'''

BAD_FILES = [
    ("unknown key", ('kind = "fidelity"', 'kind = "fidelity"\ncolour = "red"'), "colour"),
    ("bad band", ("approx = 11.0, tolerance = 0.25", "approx = 11.0, width = 2"), "band"),
    ("exact approx", ("approx = 11.0, tolerance = 0.25", "approx = 11.0"), "never an exact"),
    ("no reason", ("reason = \"thesis says 'about': ±25 %\"", 'reason = ""'), "reason"),
    ("bad direction", ('"higher_is_better"', '"up"'), "direction"),
    ("bad metric name", ('"bandwidth_90deg_hz"', '"Bandwidth"'), "unit suffix"),
    ("bad kind", ('kind = "fidelity"', 'kind = "nice"'), "kind"),
    ("toml syntax", ('page = 55', 'page = 55 55'), "TOML syntax error"),
    ("dangling reference", ("approx = 11.0, tolerance = 0.25",
                            'less_than_reference = "Z9:frequency_hz"'), "names no row"),
    ("between reversed", ("approx = 11.0, tolerance = 0.25", "between = [14.0, 8.0]"),
     "must not exceed"),
]


@pytest.mark.parametrize("name,change,words", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_malformed_figures_file(tmp_path, name, change, words):
    assert change[0] in ROW
    path = tmp_path / "figures.toml"
    path.write_text(ROW.replace(*change, 1), encoding="utf-8")
    with pytest.raises(CatalogueError) as info:
        load_figures(path)
    message = str(info.value)
    assert str(path) in message and words in message
    if name != "toml syntax":
        assert "figure 'S1'" in message and "key 'row[0]" in message


def test_fidelity_row_needs_a_check(tmp_path):
    path = tmp_path / "figures.toml"
    path.write_text(ROW.split("[[row.check]]")[0], encoding="utf-8")
    with pytest.raises(CatalogueError, match=r"figure 'S1': a fidelity row needs at least one"):
        load_figures(path)


def test_duplicate_row(tmp_path):
    path = tmp_path / "figures.toml"
    path.write_text(ROW + ROW.replace("schema = 1\n", ""), encoding="utf-8")
    with pytest.raises(CatalogueError, match="duplicate figure id"):
        load_figures(path)


def test_rows_are_frozen(table):
    with pytest.raises(Exception):
        table["S1"].kind = "requirement"
