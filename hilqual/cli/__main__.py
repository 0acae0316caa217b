"""``python -m hilqual.cli``: the command line."""

import sys

from hilqual.cli import main

sys.exit(main())
