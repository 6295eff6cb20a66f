"""``python -m switchpot.sweep ...``: the ``sweep`` subcommand alone
(:func:`switchpot.sweep.cli.main`)."""

import sys

from switchpot.sweep.cli import main

sys.exit(main())
