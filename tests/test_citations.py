"""hilqual.citations: a table of sources, register(key), and collecting what a run used."""

import pytest

from hilqual import citations


def test_collecting_gathers_in_order_once():
    with citations.collecting() as used:
        citations.register("Driscoll2005")
        citations.register("Welch1967")
        citations.register("Driscoll2005")
    assert used == ["Driscoll2005", "Welch1967"]


def test_nested_blocks_each_get_theirs():
    with citations.collecting() as outer:
        citations.register("Driscoll2005")
        with citations.collecting() as inner:
            citations.register("Karnopp1985")
        citations.register("Manring2002")
    assert outer == ["Driscoll2005", "Karnopp1985", "Manring2002"]
    assert inner == ["Karnopp1985"]


def test_nothing_left_behind_outside_a_block():
    citations.register("Driscoll2005")         # a model called outside any run
    with citations.collecting() as used:
        pass
    assert used == []


def test_a_block_closes_on_error():
    with pytest.raises(RuntimeError):
        with citations.collecting() as used:
            citations.register("Welch1967")
            raise RuntimeError("a failed experiment")
    with citations.collecting() as after:
        pass
    assert used == ["Welch1967"] and after == []


def test_unknown_key_is_an_error_with_a_suggestion():
    with pytest.raises(KeyError, match="did you mean 'Driscoll2005'"):
        citations.register("Driscol2005")
    with pytest.raises(KeyError, match="unknown citation key"):
        citations.text("nobody")


def test_entries_are_what_results_json_holds():
    entries = citations.entries(["Driscoll2005", "Welch1967", "Driscoll2005"])
    assert [e["key"] for e in entries] == ["Driscoll2005", "Welch1967"]
    assert entries[0]["text"].startswith("Driscoll, S. (2005). The Design and Qualification")
    assert all(set(e) == {"key", "text"} for e in entries)


def test_every_source_has_full_text():
    for key, text in citations.SOURCES.items():
        assert len(text) > 40 and text == citations.text(key)
