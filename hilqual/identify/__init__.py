"""``hilqual identify``: calibrate a twin's declared uncertain parameters on training figures
and judge it on held-out ones.

Layers (one module per concept):

- :mod:`.spec` -- the identification spec (``experiments/identify/*.toml``);
- :mod:`.parameters` -- declared ranges (:mod:`hilqual.uncertain`) → the optimiser's unit cube;
- :mod:`.objective` -- distances of the training criteria from their bands;
- :mod:`.evaluate` -- one evaluation where a worker runs it; :mod:`.store` -- its SQLite row;
- :mod:`.optimise` -- CMA-ES or differential evolution through :mod:`hilqual.executors`;
- :mod:`.identifiability` -- sensitivities, Gauss–Newton Hessian, correlations at the optimum;
- :mod:`.rigfile`, :mod:`.compare`, :mod:`.outputs`, :mod:`.report` -- the folder it writes;
- :mod:`.measured` -- a figures file from a run on a recorded rig.
"""

from hilqual.identify.measured import figures_from_results
from hilqual.identify.runner import IdentifyRun, prepare_identification, run_identification
from hilqual.identify.spec import IdentifySpec, load_identify_spec, parse_identify_spec

__all__ = ["IdentifySpec", "IdentifyRun", "load_identify_spec", "parse_identify_spec",
           "prepare_identification", "run_identification", "figures_from_results"]
