"""Reading TOML files: a text parsed once per process, each caller its own copy; the figures
table loaded again only when its file changes."""

import tomllib

import pytest

from hilqual._toml import loads, read_toml
from hilqual.errors import CatalogueError, InputError
from hilqual.qualify.figures import FIGURES_FILE, load_figures

TEXT = 'a = 1\n[t]\nlist = [1, 2]\nwhen = 1979-05-27T07:32:00Z\n'


def test_each_call_gets_its_own_copy():
    first = loads(TEXT)
    first["t"]["list"].append(3)
    first["b"] = 2
    assert loads(TEXT) == tomllib.loads(TEXT)


def test_a_changed_file_is_read_again(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text(TEXT)
    assert read_toml(path, what="test")["a"] == 1
    path.write_text(TEXT.replace("a = 1", "a = 2"))
    assert read_toml(path, what="test")["a"] == 2
    path.write_text("a = ")
    with pytest.raises(InputError, match="TOML syntax error"):
        read_toml(path, what="test")


def test_figures_loaded_once_while_the_file_stays_the_same(tmp_path):
    assert load_figures() is load_figures()
    copy = tmp_path / "figures.toml"
    copy.write_text(FIGURES_FILE.read_text(encoding="utf-8"), encoding="utf-8")
    table = load_figures(copy)
    assert table is not load_figures() and table.source == copy
    assert [row.id for row in table.rows] == [row.id for row in load_figures().rows]
    copy.write_text("schema = ")
    with pytest.raises(CatalogueError, match="TOML syntax error") as info:
        load_figures(copy)
    assert str(copy) in str(info.value)
