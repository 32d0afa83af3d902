"""``python -m gearsym``: the command line (see :mod:`gearsym.cli`)."""

import sys

from gearsym.cli import main

if __name__ == "__main__":
    sys.exit(main())
