"""``python -m switchpot.sweep ...``: the ``sweep`` subcommand alone
(:func:`switchpot.sweep.cli.main`)."""

import sys

from switchpot.sweep.cli import main

# guarded, so that importing the module (as the docs' API discovery does) runs nothing
if __name__ == "__main__":
    sys.exit(main())
