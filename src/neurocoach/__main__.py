"""``python -m neurocoach``: the same as the ``neurocoach`` command."""

import sys

from neurocoach.cli import main

if __name__ == "__main__":
    sys.exit(main())
