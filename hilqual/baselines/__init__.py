"""Trace baselines: a run's traces against the approved run's, in tolerance tubes.

A change can keep every metric in its band and still move a response (a pressure spike's
shape, a ring after a stop).  ``hilqual approve RUN_DIR`` keeps the compared signals of the
approved run's traces (:mod:`.approved`); each later run compares its traces with them, one
tube per signal (:mod:`.compare`, the tube of :mod:`hilqual.metrics.tube`), with the
tolerances its experiment declares or the defaults (:mod:`.tolerances`); a signal that leaves
its tube is a regression of the gate (:mod:`.document`).
"""
