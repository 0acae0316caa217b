"""The metrics' defaults that other layers state too (the catalogue's options, the report's
drawing, ``hilqual analyze``): each once, here, in a module that loads nothing."""

__all__ = ["SETTLING_BAND", "COHERENCE_MIN"]

#: the settling band of a step metric unless it says another [fraction of the step]
SETTLING_BAND = 0.02
#: a bin of a frequency response is trusted from this magnitude-squared coherence up [1]
COHERENCE_MIN = 0.8
