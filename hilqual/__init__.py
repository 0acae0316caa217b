"""hilqual: experiment and qualification harness for hydraulic Hardware-in-the-Loop emulators.

The simulated rig is a digital twin of the 2005 Georgia Tech motor-pair HIL rig
(Driscoll, *The Design and Qualification of a Hydraulic Hardware-in-the-Loop
Simulator*, M.S. thesis, Georgia Tech, 2005).
"""

from hilqual.errors import (
    CatalogueError,
    HilqualError,
    InputError,
    RigFileError,
    SimulationError,
    TraceError,
)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "HilqualError",
    "InputError",
    "RigFileError",
    "CatalogueError",
    "TraceError",
    "SimulationError",
]
