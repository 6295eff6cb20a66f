"""``python -m switchpot ...``: the ``switchpot`` command line (:func:`switchpot.cli.console`)."""

from switchpot.cli import console

if __name__ == "__main__":
    console()
