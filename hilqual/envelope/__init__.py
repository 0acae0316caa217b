"""The envelope map: which actuator can emulate which environment.

The infinite cylinder (pressure-to-flow causality) swept over virtual mass -- by the
natural frequency of the mass on the oil of the port hoses, 1-50 Hz -- and mean valve flow
(0-20 l/min), run on each rig of the spec through the suite's run path; per point, whether
the emulation qualifies (H1 and a Q2-style tracking NRMSE), a map per rig and the region
where each is the better choice: the thesis's qualitative claim (valves fast but faltering
at low flow, K1/K2; motors slow but holding at zero flow, ch. VII) made quantitative.
Written as ``summary.json`` and ``envelope.html``.

Modules: :mod:`.spec` (the spec and its grid), :mod:`.run` (tasks, verdicts, summary),
:mod:`.report` (the maps and the page).
"""

from hilqual.envelope.spec import EnvelopeSpec, load_envelope_spec

__all__ = ["EnvelopeSpec", "load_envelope_spec"]
