"""``python -m neurocoach.cli``: the ``neurocoach`` command."""

import sys

from neurocoach.cli import main

sys.exit(main())
