"""hilqual: experiment and qualification harness for hydraulic Hardware-in-the-Loop emulators.

The simulated rig is a digital twin of the 2005 Georgia Tech motor-pair HIL rig
(Driscoll, *The Design and Qualification of a Hydraulic Hardware-in-the-Loop
Simulator*, M.S. thesis, Georgia Tech, 2005).  The package's root holds only its version and
its exception classes (:mod:`hilqual.errors`); everything else is imported where it is used.
"""

from hilqual import errors
from hilqual.errors import *  # noqa: F401,F403  (the exception classes, errors.__all__)

__version__ = "0.1.0"

__all__ = ["__version__", *errors.__all__]
