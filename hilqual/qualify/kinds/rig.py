"""The kinds that read more than the trace: a rig-file value read back, a comparison with a
real backhoe's reference record, and the closed-form figures of an emulated environment."""

from __future__ import annotations

import numpy as np

from hilqual.errors import TraceError
from hilqual.metrics import levels
from hilqual.qualify.kinds.context import ENVIRONMENT_MEMO, Context, Missing, Spec, pint_unit
from hilqual.qualify.reference import BACKHOE_DATA, load_reference_trace
from hilqual.units import convert, metric_unit

__all__ = ["rig_parameter", "compare_reference", "emulation"]


def rig_parameter(spec: Spec, ctx: Context) -> float:
    opts = spec.typed_options
    try:
        value = sum(ctx.rig[k] for k in opts.keys) * opts.times
        if opts.minus_parameter is not None:
            value -= ctx.rig[opts.minus_parameter]
    except KeyError as exc:
        raise Missing(str(exc).strip("'\"")) from None
    if opts.from_unit is not None:
        return float(convert(value, opts.from_unit, pint_unit(metric_unit(spec.name))))
    return value


def compare_reference(spec: Spec, ctx: Context) -> float:
    """Peak of ``output`` in ``window`` over the peak of the reference trace's column.

    The reference is read with its provenance (:func:`hilqual.qualify.reference.load_reference_trace`);
    a synthetic one, or one that fails validation, gives NaN with the reason.
    """
    opts = spec.typed_options
    path = BACKHOE_DATA / "traces" / opts.reference
    if not path.is_file():
        raise Missing(f"no measured or digitised reference {opts.reference} in "
                       "reference_data/backhoe/traces/ (a synthetic trace is refused for "
                       "fidelity verdicts)")
    try:
        reference = load_reference_trace(path)
    except TraceError as exc:
        raise Missing(f"reference refused: {exc}") from None
    if reference.kind == "synthetic":
        raise Missing(f"reference {opts.reference} is synthetic: refused for fidelity verdicts")
    # the sidecar's [compare] columns map reference columns to emulation columns
    mapped = [ref for ref, emulated in reference.columns.items() if emulated == spec.output]
    column = opts.reference_column or (mapped[0] if mapped else spec.output)
    if column not in reference.frame.columns:
        raise Missing(f"reference {opts.reference} has no column {column!r}")
    measured = levels.window_max(ctx.t, ctx.column(spec.output), spec.window)
    return measured / float(reference.frame[column].max())


def emulation(spec: Spec, ctx: Context) -> float:
    """A closed-form figure of the experiment's environment on the rig
    (:func:`hilqual.environments.feasibility.emulation_figures`); ``at`` (a time) reads the
    backhoe's moment arm off the trace at that instant."""
    from hilqual.environments.dispatch import make_environment_on_rig
    from hilqual.environments.feasibility import emulation_figures

    opts = spec.typed_options
    spec_env = ctx.experiment.environment
    if spec_env is None:
        raise Missing("the experiment has no [environment]")
    if ctx.rig.rig is None:
        raise Missing("closed-form emulation figures need the twin's rig file")
    environment = ctx.once(ENVIRONMENT_MEMO, lambda: make_environment_on_rig(
        spec_env.kind, spec_env.parameters, ctx.rig.rig, file=ctx.experiment.source))
    arm = None
    if opts.at is not None:
        index = int(np.searchsorted(ctx.t, opts.at))
        arm = float(ctx.column("env_moment_arm_m")[min(index, ctx.t.size - 1)])
    figures = emulation_figures(environment, ctx.rig.rig, moment_arm_m=arm)
    if opts.quantity not in figures:
        raise Missing(f"{opts.quantity} does not apply to {spec_env.kind}")
    return figures[opts.quantity]
