"""The typed results of a run: results.json (schema 3, docs/RESULTS.md) and junit.xml.

:class:`Results` is the whole document, each fact once; :func:`load_results` reads a run
folder's results.json (schema 3, or schema 2 upgraded); :func:`write_results` and
:func:`write_junit` write the two files atomically.
"""

from hilqual.results.io import READABLE_SCHEMAS, load_results, results_from_document, write_results
from hilqual.results.junit import write_junit
from hilqual.results.model import (SCHEMA, Baseline, Criterion, Experiment, Gate, Health,
                                   History, Metric, Regression, Required, Results)
from hilqual.results.upgrade import schema2, upgrade

__all__ = ["SCHEMA", "READABLE_SCHEMAS", "Results", "Experiment", "Metric", "Criterion",
           "Health", "Gate", "Required", "Regression", "Baseline", "History", "load_results",
           "results_from_document", "write_results", "write_junit", "schema2", "upgrade"]
