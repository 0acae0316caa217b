"""``hilqual list`` reads the catalogue's index (id, title, figures) without loading the schema,
the units or the rig: the same listing as the validated catalogue, and the errors it can see."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hilqual.catalogue.index import catalogue_index
from hilqual.catalogue.loader import load_catalogue
from hilqual.errors import CatalogueError
from hilqual.paths import DEFAULT_CATALOGUE

#: runs ``hilqual list --json`` in a fresh interpreter and says which heavy modules it loaded
_CHILD = """
import contextlib, io, json, sys
from hilqual.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    code = main(["list", "--json"])
heavy = sorted(m for m in ("numba", "pint", "pydantic", "scipy", "pandas", "matplotlib",
                           "hilqual.rig", "hilqual.catalogue.schema") if m in sys.modules)
print(json.dumps({"code": code, "heavy": heavy, "listed": json.loads(out.getvalue())}))
"""


def test_the_index_lists_what_the_validated_catalogue_holds():
    validated = [{"id": e.id, "title": e.title, "figures": list(e.figures)}
                 for e in load_catalogue(DEFAULT_CATALOGUE)]
    assert catalogue_index(DEFAULT_CATALOGUE) == validated


def test_list_imports_nothing_heavy():
    done = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                          check=True, timeout=120)
    report = json.loads(done.stdout)
    assert report["code"] == 0 and report["heavy"] == []
    assert "S1-speed-chirp" in [e["id"] for e in report["listed"]]


def _write(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("text, key, words", [
    ('title = "no id"\n', "id", "'id' must be a non-empty string"),
    ('id = "X1"\n', "title", "'title' must be a non-empty string"),
    ('id = "X1"\ntitle = "t"\nfigures = "S1"\n', "figures", "'figures' must be a list"),
    ('id = "X1\n', "id", "TOML syntax error"),
])
def test_what_cannot_be_listed_is_named(tmp_path, text, key, words):
    path = _write(tmp_path, "x.toml", text)
    with pytest.raises(CatalogueError) as caught:
        catalogue_index(tmp_path)
    assert caught.value.file == str(path) and caught.value.key == key
    assert words in str(caught.value)


def test_a_duplicate_id_names_both_files(tmp_path):
    first = _write(tmp_path, "a.toml", 'id = "X1"\ntitle = "one"\n')
    second = _write(tmp_path, "b.toml", 'id = "X1"\ntitle = "two"\n')
    with pytest.raises(CatalogueError) as caught:
        catalogue_index(tmp_path)
    assert caught.value.file == str(second) and str(first) in str(caught.value)
