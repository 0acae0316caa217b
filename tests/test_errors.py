"""The one wording of every "did you mean" hint (hilqual.errors.did_you_mean)."""

from __future__ import annotations

import doctest

from hypothesis import given
from hypothesis import strategies as st

import hilqual.errors
from hilqual.errors import did_you_mean


def test_doctest_examples_hold():
    assert doctest.testmod(hilqual.errors).failed == 0


def test_the_closest_choices():
    assert did_you_mean("presure_a", ["pressure_a", "pressure_b", "speed_a"]) == \
        "did you mean 'pressure_a'?"
    two = did_you_mean("pressure", ["pressure_a", "pressure_b"], n=2)
    assert two in ("did you mean 'pressure_a' or 'pressure_b'?",
                   "did you mean 'pressure_b' or 'pressure_a'?")
    assert did_you_mean("S1", [], n=3) == ""


@given(st.text(min_size=1, max_size=12), st.lists(st.text(max_size=12), max_size=8))
def test_a_hint_names_only_given_choices(word, choices):
    hint = did_you_mean(word, choices, n=2)
    assert hint == "" or (hint.startswith("did you mean ") and hint.endswith("?"))
    named = [c for c in choices if repr(c) in hint]
    assert bool(hint) == bool(named)


def test_an_exact_choice_is_offered_first():
    assert did_you_mean("speed_b", ["speed_a", "speed_b"]) == "did you mean 'speed_b'?"
