"""Per-step command series: one value or one sample per controller step.

The one rule every rig's stimulus follows (the twin's :func:`hilqual.rig.simulate`, the
servo-valve rig's, the adapters' command profiles): a scenario field is ``None`` (the rig's
default), a scalar (held for the whole run) or exactly one sample per controller step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hilqual.errors import InputError

__all__ = ["per_step"]


def per_step(value: Any, n: int, name: str, default: float) -> np.ndarray:
    """``value`` as a fresh C-contiguous float array of ``n`` samples.

    ``None`` gives ``default`` throughout, a scalar is held; an array must have shape ``(n,)``,
    else an :class:`InputError` names ``name`` (the scenario key) and the shape it got.
    """
    if value is None:
        return np.full(n, float(default))
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.shape != (n,):
        raise InputError(f"expected one value or {n} samples (one per controller step), got "
                         f"shape {array.shape}", key=name)
    return np.array(array, dtype=float, order="C", copy=True)
