"""An adapter's :class:`hilqual.qualify.rigview.RigView`: what the qualification may know
of the rig behind it."""

from __future__ import annotations

from hilqual.qualify.rigview import RigView

__all__ = ["rig_view"]


def rig_view(adapter) -> RigView:
    """The facts of ``adapter``'s rig the measuring layer and the health check read: the
    adapter's own :meth:`~hilqual.adapters.RigAdapter.view` (the twin: its rig file; the
    servo-valve rig: its bench's transducers, no torque; an FMU or recorded runs: the
    harness-side rig file's limits, their stated full scales, no rig file)."""
    return adapter.view()
