"""The package's shape: no import cycle, no import up the layers, modules and functions of a
readable size, every command in hilqual/cli/, a command line that starts fast, and sources that
speak of the code (no design notes outside the repository, no issue numbers).

The import graph is grimp's (module-level and function-level imports alike: a cycle through
a lazy import is still a cycle of the design).  Sizes: no module over 450 lines, with no
exception (a longer one is split by what its parts do), and no function over 60 lines except
the compiled engine loop.
"""

import ast
import json
import re
import subprocess
import sys
from pathlib import Path


PACKAGE = Path(__file__).resolve().parents[1] / "hilqual"
#: functions allowed to be longer (with the reason)
LONG_FUNCTIONS = {
    "run_compiled": "the compiled engine loop: one numba function per run, every step inline",
    "closed_loop_step": "the compiled controller step, read top to bottom in the rig's signal "
                        "order (sensors, environment, controllers, amplifier, plant)",
    "plant_rhs": "the plant's right-hand side: every state's derivative in one compiled "
                 "function, the valve-to-supply flow path in order",
}
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 450, 60
#: a citation of a note that is not in the repository, or of an issue by number
OUTSIDE_REFERENCE = re.compile(r"DESIGN\.md|ACCEPTANCE\.md|STYLE\.md|\bissue #?\d+", re.IGNORECASE)


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for module in sorted(edges):
        if module not in index:
            visit(module)
    return found


def test_no_import_cycle():
    import grimp  # a test dependency (pyproject: the test extra)
    graph = grimp.build_graph("hilqual", cache_dir=None)
    edges = {m: set(graph.find_modules_directly_imported_by(m)) for m in graph.modules}
    assert _cycles(edges) == []


#: the package's layers, top to bottom: a module imports only from its own layer or below
#: (at run time; an annotation's type may come from above under ``TYPE_CHECKING``).  Within a
#: layer the packages may use each other.
LAYERS = (
    ("cli",),                                               # the command line
    ("envelope",),                                          # studies over studies
    ("pytest_plugin", "identify", "sweep", "sizing"),       # the studies
    ("suite",),                                             # one run of a catalogue
    ("compare", "adapters"),                                # rigs behind one boundary; runs side by side
    ("report", "catalogue"),                                # the pages; the experiments as data
    ("analysis", "servovalve"),                             # the twin linearised; a second rig type
    ("qualify", "rig"),                                     # metric kinds, bands, verdicts; the motor rig
    ("store", "traceio", "executors", "baselines", "environments", "rigfile", "results"),
    ("metrics", "_sqlite", "limits", "_toml", "tracefile", "units", "timings", "uncertain",
     "series", "_units_pint", "_quantities"),
    ("_git", "errors", "citations", "paths", "fileio", "interrupts", "_spec", "csvformat",
     "columns", "_jit_cache"),
)


def test_no_import_runs_up_the_layers():
    import grimp

    graph = grimp.build_graph("hilqual", cache_dir=None, exclude_type_checking_imports=True)
    listed = {name for layer in LAYERS for name in layer}
    top = {m.split(".")[1] for m in graph.modules if m.count(".") >= 1}
    assert top - listed == set(), "every top-level module or package of hilqual has a layer"
    illegal = graph.find_illegal_dependencies_for_layers(
        layers=[grimp.Layer(*layer, independent=False) for layer in LAYERS],
        containers={"hilqual"})
    assert sorted(f"{d.importer} -> {d.imported}: "
                  + "; ".join(f"{sorted(r.heads)} ... {sorted(r.tails)}" for r in d.routes)
                  for d in illegal) == []


#: imports each module of argv[2] (JSON) alone in a child forked from this process, which has
#: loaded only third-party libraries; the packages of argv[1] first, each child writing the
#: hilqual modules its import loaded; a module that its own package's import loaded is not
#: imported again (importing it alone imports its package first: the same import); prints
#: the modules whose import failed, then how many children ran
_IMPORT_ALONE = """
import importlib, json, os, sys, tempfile
import numpy, scipy.signal, scipy.io, pandas, numba, pint, pydantic, matplotlib
import scipy.optimize, scipy.ndimage, scipy.linalg, scipy.interpolate, scipy.stats
import matplotlib.figure, matplotlib.ticker, matplotlib.backends.backend_agg
import tomlkit, jinja2, markupsafe, pytest
from pydantic import BaseModel, ConfigDict, Field
packages, modules = json.loads(sys.argv[1]), json.loads(sys.argv[2])
bad, running, loaded, started = [], {}, {}, 0
folder = tempfile.mkdtemp()
def reap():
    pid, status = os.wait()
    name = running.pop(pid)
    if status != 0:
        bad.append(name)
    else:
        with open(os.path.join(folder, name)) as f:
            loaded[name] = set(f.read().split())
def start(name):
    global started
    while len(running) >= (os.cpu_count() or 1):
        reap()
    pid = os.fork()
    if pid == 0:
        try:
            importlib.import_module(name)
            names = [m for m in sys.modules if m == "hilqual" or m.startswith("hilqual.")]
            with open(os.path.join(folder, name), "w") as f:
                f.write(" ".join(names))
        except BaseException as exc:
            print(name, type(exc).__name__, exc, file=sys.stderr)
            os._exit(1)
        os._exit(0)
    running[pid] = name
    started += 1
for name in packages:
    start(name)
while running:
    reap()
for name in modules:
    if name not in packages and name not in loaded.get(name.rpartition(".")[0], ()):
        start(name)
while running:
    reap()
print(sorted(bad))
print(started, "children")
"""


def test_every_module_imports_on_its_own():
    """Each hilqual module imported alone (an import that only works after another hilqual
    module happens to be loaded is an import-order bug).  A child process is forked per module
    from a parent that has loaded only the third-party libraries, so each child starts with no
    hilqual module loaded; one child per core at a time.  The parent loads every third-party
    library a hilqual module imports at its top (each child would import them again).  A
    module that its package's own import loads is covered by the package's child: imported
    alone, it would first import its package, which loads it -- that same import."""
    files = [p for p in PACKAGE.rglob("*.py") if p.name != "__main__.py"]

    def name(path: Path) -> str:
        return ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(
            ".__init__")

    modules = sorted(name(p) for p in files)
    packages = sorted(name(p) for p in files if p.name == "__init__.py")
    result = subprocess.run([sys.executable, "-c", _IMPORT_ALONE, json.dumps(packages),
                             json.dumps(modules)], capture_output=True, text=True, timeout=600)
    lines = result.stdout.strip().splitlines()
    assert len(lines) >= 2 and lines[-2] == "[]", result.stdout + result.stderr
    # every module was imported: alone, or by its package's import
    assert len(modules) > 200 and int(lines[-1].split()[0]) > len(packages)


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path, path.read_text(encoding="utf-8")


def test_no_module_over_450_lines():
    long = [(str(path.relative_to(PACKAGE)), len(text.splitlines())) for path, text in _modules()
            if len(text.splitlines()) > MAX_MODULE_LINES]
    assert long == [], f"modules over {MAX_MODULE_LINES} lines: split each by what its parts do"


def test_no_function_over_60_lines_but_the_engine_loop():
    long = []
    for path, text in _modules():
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES and node.name not in LONG_FUNCTIONS:
                    long.append((f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}", n))
    assert long == []


def test_every_command_lives_in_hilqual_cli():
    from hilqual.cli import COMMANDS

    assert all(module.startswith("hilqual.cli.") for module, _ in COMMANDS.values())
    stray = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*cli*.py")
             if p.parent.name != "cli"]
    assert stray == []


def test_help_loads_nothing_heavy():
    """`hilqual --help` and `hilqual CMD --help` import no numba, pandas, scipy or pint (the
    time itself is a benchmark line: benchmarks/bench_cli.py)."""
    from hilqual.cli import COMMANDS

    for command in ("", *COMMANDS):
        code = ("import sys\nfrom hilqual.cli import main\n"
                f"try:\n    main([{command!r}, '--help'] if {command!r} else ['--help'])\n"
                "except SystemExit:\n    pass\n"
                "heavy = [m for m in ('numba', 'pandas', 'scipy', 'pint', 'matplotlib') if m in sys.modules]\n"
                "print(heavy)")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=60).stdout.strip().splitlines()[-1]
        assert out == "[]", (command, out)


def test_sources_cite_no_outside_notes_and_no_issue_numbers():
    """The .py files of hilqual/, tests/ and benchmarks/ say what they mean in terms of the
    code: no ``DESIGN.md`` / ``ACCEPTANCE.md`` (notes outside the repository) and no
    ``issue <n>``.  The thesis's figures and pages are sources and may be cited; this file
    holds the pattern and is not read."""
    root = PACKAGE.parent
    found = []
    for folder in ("hilqual", "tests", "benchmarks"):
        for path in sorted((root / folder).rglob("*.py")):
            if path == Path(__file__).resolve():
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if OUTSIDE_REFERENCE.search(line):
                    found.append(f"{path.relative_to(root)}:{n}: {line.strip()}")
    assert found == [], "\n".join(found)
