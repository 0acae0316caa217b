"""The console script's entry (``hilqual.cli.console``): main's exit code, and the process's
objects frozen out of the cyclic collector for the interpreter's exit."""

import gc

import hilqual.cli


def test_console_returns_mains_code_and_freezes_the_collector(monkeypatch):
    frozen = []
    monkeypatch.setattr(hilqual.cli, "main", lambda: 2)
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(True))
    assert hilqual.cli.console() == 2
    assert frozen == [True]


def test_the_console_script_and_python_m_use_it():
    import tomllib
    from pathlib import Path

    root = Path(hilqual.cli.__file__).resolve().parents[2]
    scripts = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert scripts["hilqual"] == "hilqual.cli:console"
    assert "sys.exit(console())" in (root / "hilqual" / "cli" / "__main__.py").read_text(encoding="utf-8")
