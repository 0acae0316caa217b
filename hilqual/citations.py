"""The sources of hilqual's models and methods, registered by the code that uses them.

After PyBaMM's ``pybamm.citations``: :data:`SOURCES` is a table of the
known sources by key with their full text; a model or metric calls :func:`register` with its
key when it runs; a runner gathers what was registered while it ran an experiment with
:func:`collecting`, and writes :func:`entries` into results.json (``citations``, schema 2),
which the report lists.  Nothing is guessed from experiment ids.

    >>> from hilqual import citations
    >>> with citations.collecting() as used:
    ...     citations.register("Driscoll2005")
    >>> used
    ['Driscoll2005']

Registration is per process: a worker process collects its own keys and returns them with
its result.  Outside :func:`collecting`, :func:`register` only checks the key, so importing
or calling a model never leaves state behind between runs.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Iterable, Iterator

from hilqual.errors import did_you_mean

__all__ = ["SOURCES", "register", "collecting", "entries", "text"]

#: key -> the source's full text (BibTeX-style keys: author and year)
SOURCES: dict[str, str] = {
    "Driscoll2005": (
        "Driscoll, S. (2005). The Design and Qualification of a Hydraulic Hardware-in-the-Loop "
        "Simulator. M.S. thesis, School of Mechanical Engineering, Georgia Institute of "
        "Technology, Atlanta, GA."),
    "Manring2002": (
        "Manring, N. D. & Kasaragadda, S. B. (2002). The theoretical flow ripple of an external "
        "gear pump. Proc. ASME IMECE, pp. 19-27, New Orleans (thesis ref. [1]; journal version "
        "J. Dyn. Sys., Meas., Control 125(3), 2003)."),
    "Karnopp1985": (
        "Karnopp, D. (1985). Computer simulation of stick-slip friction in mechanical dynamic "
        "systems. J. Dyn. Sys., Meas., Control 107(1), 100-103."),
    "Kontz2005": (
        "Kontz, M.: kinematics and dynamics of the backhoe boom, credited in Driscoll (2005), "
        "Fig. 52; ch. V, Figs. 51-56 and 60."),
    "Ramden1998": (
        "Ramden, C., Jansson, A. & Palmberg, J. O. (1998). Design and analysis of a load "
        "simulator for testing hydraulic valves. 10th Bath Int. Fluid Power Workshop; Ramden, "
        "C. & Palmberg, J. O. (1999), Load simulation, 6th Scand. Int. Conf. on Fluid Power, "
        "Tampere (thesis refs. [11]-[13])."),
    "Thayer1965": (
        "Thayer, W. J. (1965). Transfer functions for Moog servovalves. Moog Technical "
        "Bulletin 103, Moog Inc., East Aurora, NY."),
    "Merritt1967": (
        "Merritt, H. E. (1967). Hydraulic Control Systems. Wiley, New York."),
    "Welch1967": (
        "Welch, P. D. (1967). The use of fast Fourier transform for the estimation of power "
        "spectra. IEEE Trans. Audio Electroacoust. 15(2), 70-73."),
    "Bendat2010": (
        "Bendat, J. S. & Piersol, A. G. (2010). Random Data: Analysis and Measurement "
        "Procedures, 4th ed., Wiley (H1 estimate and coherence)."),
    "LBNLFunnel": (
        "Lawrence Berkeley National Laboratory, funnel / pyfunnel, github.com/lbl-srg/funnel: "
        "the tolerance-funnel comparison of traces."),
    "ModelicaCsvCompare": (
        "Modelica Association, CSV Result Compare (csv-compare), "
        "github.com/modelica-tools/csv-compare: the tolerance tube of rectangles (a time and a "
        "value tolerance) around a reference curve."),
    "ClopperPearson1934": (
        "Clopper, C. J. & Pearson, E. S. (1934). The use of confidence or fiducial limits "
        "illustrated in the case of the binomial. Biometrika 26(4), 404-413."),
    "DeereBackhoe2005": (
        "Real John Deere 4410/47 backhoe, as reported in Driscoll (2005), Figs. 57-58 and "
        "p. 92: the features of reference_data/backhoe/features.toml."),
}

_active: list[list[str]] = []  # the open collections, innermost last


def _check(key: str) -> None:
    if key not in SOURCES:
        hint = did_you_mean(key, SOURCES)
        hint = f" ({hint})" if hint else ""
        raise KeyError(f"unknown citation key {key!r}{hint}; known: {', '.join(SOURCES)}")


def register(key: str) -> None:
    """Note that the source ``key`` of :data:`SOURCES` was used.

    Every open :func:`collecting` block records it once, in the order first registered.

    Raises
    ------
    KeyError
        ``key`` is not in :data:`SOURCES` (a programming error: add the source first).
    """
    _check(key)
    for keys in _active:
        if key not in keys:
            keys.append(key)


@contextmanager
def collecting() -> Iterator[list[str]]:
    """Collect the keys registered inside the ``with`` block (nested blocks each get theirs).

    Yields the list, which is filled while the block runs and stays valid after it.
    """
    keys: list[str] = []
    _active.append(keys)
    try:
        yield keys
    finally:
        _active.remove(keys)


def text(key: str) -> str:
    """The full text of the source ``key`` (KeyError for an unknown key)."""
    _check(key)
    return SOURCES[key]


def entries(keys: Iterable[str]) -> list[dict]:
    """``[{"key", "text"}]`` of ``keys`` (first occurrence kept), as results.json holds them."""
    out, seen = [], set()
    for key in keys:
        if key not in seen:
            seen.add(key)
            out.append({"key": key, "text": text(key)})
    return out
