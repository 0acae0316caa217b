"""The qualification suite: run the catalogue, evaluate verdicts, write results, keep history.

runner     experiment spec → Scenario → trace → metrics, in a process pool
verdicts   criteria of figures.toml applied to what was measured, the gate's exit code
results    results.json (docs/RESULTS.md) and junit.xml, written atomically
store      the run history (``reports/history.sqlite``) and the regression baseline
"""
