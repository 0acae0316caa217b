"""``python -m hilqual.cli``: the command line."""

import sys

from hilqual.cli import console

sys.exit(console())
