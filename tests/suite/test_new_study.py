"""A new study is one class: it plans catalogue tasks, runs on the one study path and judges
them by the one verdict rule, and adds only its own question.

The example study asks how much each metric moves with the noise seed: it runs chosen
experiments at several seeds (``plan_tasks``) as a :class:`CatalogueStudy` -- handed to
:func:`hilqual.suite.study.run_study`, each rig is prepared once, a failed rig an error
result, the tasks run on the executor of ``jobs`` -- and its :meth:`evaluate` gives the
suite's verdicts (``evaluate_experiments``: bands, seeds, H1) and, beside them, the spread
(max - min over the seeds) of each metric.  Nothing in hilqual is changed for it.
"""

import math

from hilqual.adapters import make_adapter
from hilqual.catalogue.loader import load_catalogue
from hilqual.paths import DEFAULT_CATALOGUE
from hilqual.qualify.figures import load_figures
from hilqual.suite.execute import CatalogueStudy
from hilqual.suite.runner import plan_tasks
from hilqual.suite.study import run_study
from hilqual.suite.verdicts import evaluate_experiments


class SeedSpread(CatalogueStudy):
    """(the suite's outcomes, {experiment id: {metric: max - min over the seeds}})."""

    def __init__(self, experiment_ids, seeds, rig=None):
        self.figures, self.seeds = load_figures(), tuple(seeds)
        catalogue = load_catalogue(DEFAULT_CATALOGUE, figures=self.figures)
        self.experiments = [catalogue.get(i) for i in experiment_ids]
        adapter = make_adapter(rig)
        super().__init__(plan_tasks(self.experiments, rig_path=rig, rig_overrides={},
                                    experiment_overrides={}, seeds=self.seeds, traces_dir=None,
                                    figures=self.figures, quiet=adapter.runs_quiet),
                         preparing=adapter.preparing)

    def evaluate(self):
        results, _ = super().evaluate()
        outcomes = evaluate_experiments(self.experiments, results, self.figures, seeds=self.seeds)
        spread = {}
        for experiment in self.experiments:
            runs = [r for r in results if r.experiment_id == experiment.id and not r.quiet
                    and not r.error]
            values = {name: [r.metrics[name].value for r in runs] for name in runs[0].metrics}
            spread[experiment.id] = {name: max(v) - min(v) for name, v in values.items()
                                     if all(math.isfinite(x) for x in v)}
        return outcomes, spread


def test_the_seed_spread_study_reads_the_shared_path():
    outcomes, spread = run_study(SeedSpread(["S3-speed-step"], seeds=(0, 1, 2)))
    (s3,) = outcomes
    assert [c.verdict.figure for c in s3.criteria] == ["S3", "S4", "R5"]
    assert s3.health.verdict == "pass"  # H1 read the quiet re-run the plan added
    # the delay is a sample count of the amplifier's clock: the noise does not move it
    assert spread["S3-speed-step"]["delay_s"] == 0.0
    assert 0.0 <= spread["S3-speed-step"]["settling_time_s"] < 0.02
    assert len(spread["S3-speed-step"]) == len(s3.experiment.metrics)  # the seeds' runs only
