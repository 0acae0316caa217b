"""What every model of the experiment schema shares: the pydantic base (frozen, unknown keys
rejected) and the parse of one written value into an SI float.

The models themselves are in :mod:`hilqual.catalogue.sections` (the rig's settings),
:mod:`hilqual.catalogue.metric_specs` (what is measured and judged) and
:mod:`hilqual.catalogue.experiment` (the whole file); :mod:`hilqual.catalogue.schema`
documents the keys.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict

from hilqual.units import quantity_problem

__all__ = ["Model", "si"]


class Model(BaseModel):
    """A schema model: frozen, an unknown key is an error."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)


def si(value: Any, unit: str) -> float:
    """``value`` as written (``"300 psi"``) in ``unit`` (or SI base units for a
    ``"[dimension]"``), for a validator: a bad value raises ValueError with the reason."""
    result, problem = quantity_problem(value, unit)
    if problem is not None:
        raise ValueError(problem)
    return result
